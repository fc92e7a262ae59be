# The upper bound: PPO on EBVSReach-v0 with the privileged true object pose (no event camera
# is simulated in "state" mode, so it trains about ten times faster). Reward weights and
# action noise as ppo_reach_features.yaml, so the two differ only in what they observe.
env_id: ebvs_gym/EBVSReach-v0
obs_mode: state
env_preset: learning        # the reward weights for learning (configs/env/learning.yaml)
algo: ppo
policy: MlpPolicy
algo_kwargs:
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh, log_std_init: -0.5}
n_envs: 2
vec_env: subproc
total_steps: 1000000
checkpoint_freq_steps: 50000
eval: {freq_steps: 50000, episodes: 20, seed: 10000}
