# The upper bound of the v1 pick: PPO from the true state (no event camera is simulated) on
# EBVSPick-v1, with SB3's VecNormalize; no demonstrations. The learned agents from events are
# compared with it (docs/learning.md, Learned agents).
env_id: ebvs_gym/EBVSPick-v1
obs_mode: state
algo: ppo
policy: MlpPolicy
algo_kwargs:
  n_steps: 256           # per env: 2048 transitions per update with 8 envs
  batch_size: 256
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.99            # a pick takes 100-200 decisions of 0.1 s
  gae_lambda: 0.95
  clip_range: 0.2
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh, log_std_init: -0.5}
n_envs: 8
vec_env: dummy           # the state env is cheap: one process steps all eight
normalize: {}
total_steps: 1000000
budget_minutes: 90       # the budget of the imitation runs on Pick-v1
checkpoint_freq_steps: 20000
eval: {freq_steps: 20000, episodes: 30, seed: 10000}
