# Pure RL with hindsight: SAC + SB3's HerReplayBuffer on EBVSReach-v1 through the
# goal-conditioned view (ebvs_gym.envs.goal_conditioned), from the perception features (goal estimated from events).
env_id: ebvs_gym/EBVSReach-v1
obs_mode: features
goal_conditioned: true
algo: sac
policy: MultiInputPolicy
algo_kwargs:
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: {n_sampled_goal: 4, goal_selection_strategy: future}
  buffer_size: 200000
  learning_starts: 1000
  batch_size: 256
  learning_rate: 1.0e-3
  gamma: 0.95
  train_freq: 4
  gradient_steps: 2
policy_kwargs: {net_arch: [256, 256]}
n_envs: 2
vec_env: subproc
total_steps: 200000
checkpoint_freq_steps: 20000
eval: {freq_steps: 20000, episodes: 30, seed: 10000}
