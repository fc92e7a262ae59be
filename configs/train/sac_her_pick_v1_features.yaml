# Pure RL with hindsight on the paper's task: SAC + SB3's HerReplayBuffer on EBVSPick-v1
# through the goal-conditioned view (ebvs_gym.envs.goal_conditioned: offset, angle, height
# relative to the object and lift), from the perception features: no ground truth, the goal
# estimated from events.
env_id: ebvs_gym/EBVSPick-v1
obs_mode: features
goal_conditioned: true
algo: sac
policy: MultiInputPolicy
algo_kwargs:
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: {n_sampled_goal: 4, goal_selection_strategy: future}
  buffer_size: 300000
  learning_starts: 1000
  batch_size: 256
  learning_rate: 1.0e-3
  gamma: 0.98                  # a pick is about 80 decisions: a longer horizon than Reach's
  tau: 0.05
  train_freq: 4
  gradient_steps: 2
policy_kwargs: {net_arch: [256, 256]}
n_envs: 2
vec_env: subproc
total_steps: 1000000
budget_minutes: 90           # imitation's budget on Pick
checkpoint_freq_steps: 20000
eval: {freq_steps: 20000, episodes: 30, seed: 10000}
