# The upper bound on Pick-v1: behaviour cloning of the scripted EBVS controller from the true
# state (the expert reads the perception features of the same env; the student sees only
# "state"). RL from the state under the cost reward does not pick (docs/learning.md: PPO
# hovers over the object, SAC + HER does not find the grasp in its budget); demonstrations of
# the descent and the grasp do, and so does PPO under the staged reward
# (ppo_pick_v1_state_staged).
# The same recipe as bc_pick_v1_features: clean and DART demonstrations, combined.
#   ebvs-record --policy ebvs --env ebvs_gym/EBVSPick-v1 --episodes 20 --shape all
#     --obs-mode state --seed 100000 --out pick-v1-closed-state
#   ebvs-record ... (the same) --action-noise 0.1 --out pick-v1-dart-state
#   minari combine ebvs/pick-v1-closed-state-v0 ebvs/pick-v1-dart-state-v0
#     --dataset-id ebvs/pick-v1-mixed-state-v0
env_id: ebvs_gym/EBVSPick-v1
obs_mode: state
algo: ppo
policy: MlpPolicy
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
normalize: {}
pretrain:
  dataset: ebvs/pick-v1-mixed-state-v0
  epochs: 40
  batch_size: 256
  learning_rate: 1.0e-3
  validation_fraction: 0.1
  dagger_rounds: 0
n_envs: 1
vec_env: dummy
total_steps: 0               # imitation only
eval: {freq_steps: 10000, episodes: 30, seed: 10000}
