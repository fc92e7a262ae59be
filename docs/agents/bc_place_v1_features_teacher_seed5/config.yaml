name: bc_place_teacher-seed5
env_id: ebvs_gym/EBVSPickAndPlace-v1
shape: random
obs_mode: features
reward_mode: dense
env_preset: null
env_config: {}
max_episode_steps: null
algo: ppo
policy: MlpPolicy
algo_kwargs: {}
policy_kwargs:
  net_arch:
  - 512
  - 512
  activation_fn: tanh
n_envs: 1
vec_env: dummy
frame_stack: 1
goal_conditioned: false
obs_keys: null
total_steps: 0
budget_minutes: null
checkpoint_freq_steps: 50000
seed: 5
torch_threads: 1
eval:
  freq_steps: 10000
  episodes: 10
  seed: 10000
normalize:
  observations: true
  rewards: true
  clip_obs: 10.0
pretrain:
  dataset: ebvs/place-v1-teacher-mixed-features-v0
  extra_datasets: []
  data_path: null
  epochs: 80
  batch_size: 256
  learning_rate: 0.001
  validation_fraction: 0.1
  switch_weight: 10.0
  dagger_rounds: 0
  dagger_episodes: 10
  expert: ebvs
residual: null
runs_dir: runs
