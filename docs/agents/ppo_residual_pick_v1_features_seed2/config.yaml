name: ppo_residual_bigbatch-seed2
env_id: ebvs_gym/EBVSPick-v1
shape: random
obs_mode: features
reward_mode: dense
env_preset: null
env_config:
  task:
    grasp_error_weight: 1.0
max_episode_steps: null
algo: ppo
policy: MlpPolicy
algo_kwargs:
  n_steps: 2048
  batch_size: 256
  n_epochs: 10
  learning_rate: 0.0003
  target_kl: 0.02
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
policy_kwargs:
  net_arch:
  - 256
  - 256
  activation_fn: tanh
  log_std_init: -1.2
n_envs: 2
vec_env: dummy
frame_stack: 1
goal_conditioned: false
obs_keys: null
total_steps: 400000
budget_minutes: 33.0
checkpoint_freq_steps: 10240
seed: 2
torch_threads: 1
eval:
  freq_steps: 10240
  episodes: 10
  seed: 10000
normalize:
  observations: true
  rewards: true
  clip_obs: 10.0
pretrain: null
residual:
  base: ebvs
  mode: speed
  scale: 0.9
runs_dir: runs
