name: sac_her_pick_v1_state-seed1
env_id: ebvs_gym/EBVSPick-v1
shape: random
obs_mode: state
reward_mode: dense
env_preset: null
env_config: {}
max_episode_steps: null
algo: sac
policy: MultiInputPolicy
algo_kwargs:
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs:
    n_sampled_goal: 4
    goal_selection_strategy: future
  buffer_size: 1000000
  learning_starts: 1500
  batch_size: 256
  learning_rate: 0.001
  gamma: 0.98
  tau: 0.05
  train_freq: 4
  gradient_steps: 2
policy_kwargs:
  net_arch:
  - 256
  - 256
n_envs: 4
vec_env: dummy
frame_stack: 1
goal_conditioned: true
obs_keys: null
total_steps: 1000000
budget_minutes: 60.0
checkpoint_freq_steps: 20000
seed: 1
torch_threads: 1
eval:
  freq_steps: 40000
  episodes: 30
  seed: 10000
normalize: null
pretrain: null
runs_dir: /work/main/runs
