# Does a student need memory? bc_reach_v1_features without the v1 observation's memory
# blocks (observation.goal: false drops the goal estimate carried along while the object is
# out of view, the last action and the time, and the search's next waypoint): the student
# sees only the current step's perception and proprioception (42 features), with no frames
# stacked. bc_reach_v1_features_stack4 is the same with the last four observations.
# The scripted expert keeps its own memory (its phase machine and sweep), so it still
# succeeds; the demonstrations:
#   ebvs-record --policy ebvs --env ebvs_gym/EBVSReach-v1 --episodes 60 --shape all
#     --obs-mode features --seed 100000 --config memoryless --out reach-v1-memoryless-features
env_id: ebvs_gym/EBVSReach-v1
obs_mode: features
env_preset: memoryless         # configs/env/memoryless.yaml: observation.goal false
frame_stack: 1
algo: ppo
policy: MlpPolicy
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
normalize: {}
pretrain:
  dataset: ebvs/reach-v1-memoryless-features-v0
  epochs: 40
  batch_size: 256
  learning_rate: 1.0e-3
  validation_fraction: 0.1
  dagger_rounds: 3
  dagger_episodes: 30
n_envs: 1
vec_env: dummy
total_steps: 0               # imitation only
eval: {freq_steps: 10000, episodes: 30, seed: 10000}
