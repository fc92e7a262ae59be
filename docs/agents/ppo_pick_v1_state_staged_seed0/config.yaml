name: ppo_pick_v1_state_staged-seed0
env_id: ebvs_gym/EBVSPick-v1
shape: random
obs_mode: state
reward_mode: dense
env_preset: staged
env_config: {}
max_episode_steps: null
algo: ppo
policy: MlpPolicy
algo_kwargs:
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  learning_rate: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
policy_kwargs:
  net_arch:
  - 256
  - 256
  activation_fn: tanh
  log_std_init: -0.5
n_envs: 8
vec_env: dummy
frame_stack: 1
goal_conditioned: false
obs_keys: null
total_steps: 1000000
budget_minutes: 20.0
checkpoint_freq_steps: 20000
seed: 0
torch_threads: 1
eval:
  freq_steps: 20000
  episodes: 30
  seed: 10000
normalize:
  observations: true
  rewards: true
  clip_obs: 10.0
pretrain: null
runs_dir: runs
