# RL from the true state that picks: SAC on EBVSPick-v1 with the staged reward
# (configs/env/staged.yaml), no demonstrations, no hindsight.
env_id: ebvs_gym/EBVSPick-v1
obs_mode: state
env_preset: staged
algo: sac
policy: MlpPolicy
algo_kwargs:
  buffer_size: 1000000
  learning_starts: 2000
  batch_size: 256
  learning_rate: 1.0e-3
  gamma: 0.99
  tau: 0.02
  train_freq: 4
  gradient_steps: 2
policy_kwargs: {net_arch: [256, 256]}
n_envs: 4
vec_env: dummy
normalize: {rewards: false}
total_steps: 1000000
budget_minutes: 60
checkpoint_freq_steps: 20000
eval: {freq_steps: 20000, episodes: 30, seed: 10000}
