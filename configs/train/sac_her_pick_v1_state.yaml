# Pure RL with hindsight on the paper's task: SAC + SB3's HerReplayBuffer on EBVSPick-v1
# through the goal-conditioned view (ebvs_gym.envs.goal_conditioned: offset, angle, height
# relative to the object and lift), from the true state: the upper bound.
env_id: ebvs_gym/EBVSPick-v1
obs_mode: state
goal_conditioned: true
algo: sac
policy: MultiInputPolicy
algo_kwargs:
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: {n_sampled_goal: 4, goal_selection_strategy: future}
  buffer_size: 1000000
  learning_starts: 1500       # 375 steps per env: HER samples only once an episode (300) ended
  batch_size: 256
  learning_rate: 1.0e-3
  gamma: 0.98                  # a pick is about 80 decisions: a longer horizon than Reach's
  tau: 0.05
  train_freq: 4
  gradient_steps: 2
policy_kwargs: {net_arch: [256, 256]}
n_envs: 4
vec_env: dummy
total_steps: 1000000
budget_minutes: 60
checkpoint_freq_steps: 20000
eval: {freq_steps: 40000, episodes: 30, seed: 10000}
