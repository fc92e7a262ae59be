# bc_reach_v1_features_memoryless with a short memory: the student sees its last four
# observations (frame_stack: 4, 0.4 s at v1's 0.1 s a step; zeros before an episode's
# first), stacked for cloning and DAgger as VecFrameStack stacks them in RL. The same
# demonstrations (see bc_reach_v1_features_memoryless.yaml).
env_id: ebvs_gym/EBVSReach-v1
obs_mode: features
env_preset: memoryless         # configs/env/memoryless.yaml: observation.goal false
frame_stack: 4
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
