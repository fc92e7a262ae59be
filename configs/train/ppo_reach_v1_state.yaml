# The sanity check of the v1 task: PPO from the true state (the upper bound, no event camera
# is simulated) on EBVSReach-v1, with SB3's VecNormalize. Target: >= 90 % within 200 k steps.
env_id: ebvs_gym/EBVSReach-v1
obs_mode: state
algo: ppo
policy: MlpPolicy
algo_kwargs:
  n_steps: 256           # per env: 2048 transitions per update with 8 envs
  batch_size: 256
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.98            # a reach takes 20-40 decisions of 0.1 s
  gae_lambda: 0.95
  clip_range: 0.2
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh, log_std_init: -0.5}
n_envs: 8
vec_env: dummy           # the state env is cheap: one process steps all eight
normalize: {}
total_steps: 200000
checkpoint_freq_steps: 20000
eval: {freq_steps: 20000, episodes: 30, seed: 10000}
