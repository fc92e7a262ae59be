# PPO on EBVSReach-v0 from the perception features (no ground truth in the observation).
env_id: ebvs_gym/EBVSReach-v0
obs_mode: features
# The env's default dense reward pays -|d| / 0.1 m a step and only -5 for a failure, so
# ending an episode by hitting the table beats a long search. Ten times smaller distance and
# alignment terms and a failure penalty of 50 make every failure worse than any search.
env_config:
  task: {distance_weight: 0.1, alignment_weight: 0.1, success_bonus: 10.0, failure_penalty: 50.0}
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
