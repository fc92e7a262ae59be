# PPO on EBVSReach-v0 from the perception features (no ground truth in the observation).
env_id: ebvs_gym/EBVSReach-v0
obs_mode: features
env_preset: learning        # the reward weights for learning (configs/env/learning.yaml)
algo: ppo
policy: MlpPolicy
algo_kwargs:
  n_steps: 1024          # per env: 2048 transitions per update with 2 envs
  batch_size: 256
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  clip_range: 0.2
policy_kwargs:
  net_arch: [256, 256]
  activation_fn: tanh
  log_std_init: -0.5     # std 0.6 of the [-1, 1] action: less time spent at the clip
n_envs: 2
vec_env: subproc
total_steps: 2000000
checkpoint_freq_steps: 50000
eval: {freq_steps: 100000, episodes: 20, seed: 10000}
