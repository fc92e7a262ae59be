# Pure RL with hindsight on the paper's whole task: SAC + SB3's HerReplayBuffer on
# EBVSPickAndPlace-v1 through the goal-conditioned view in Fetch's PickAndPlace form
# (ebvs_gym.envs.goal_conditioned: achieved the object's (x, y) in the world and its lift,
# desired the target on the table, lift 0), from the true state, no demonstrations. The
# view's reward (0 within 20 mm in 3-D, else -1) replaces the env's, so the preset's reward
# scheme does not matter: the id's own defaults (`place`). sac_her_pick_v1_state.yaml's SAC
# with a longer warm-up (HER samples only once an episode of 500 steps ended). Sized to the
# CPU budget, not to the issue's 1 M steps: the runs of 2026-12-24 had 8 min each
# (80 k env steps on the shared 2 cores): 0 % over three
# seeds, and their policies never attach, so every goal HER relabels is the object where it
# lies (docs/learning.md, "Learned agents on pick and place").
#   ebvs-train sac_her_place_v1_state seed=S name=sac_her_place_v1_state-seedS   # S = 0, 1, 2
env_id: ebvs_gym/EBVSPickAndPlace-v1
obs_mode: state
goal_conditioned: true
algo: sac
policy: MultiInputPolicy
algo_kwargs:
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: {n_sampled_goal: 4, goal_selection_strategy: future}
  buffer_size: 1000000
  learning_starts: 2500       # 625 steps per env: after the first episodes (500) ended
  batch_size: 256
  learning_rate: 1.0e-3
  gamma: 0.98
  tau: 0.05
  train_freq: 4
  gradient_steps: 2
policy_kwargs: {net_arch: [256, 256]}
n_envs: 4
vec_env: dummy
total_steps: 1000000
budget_minutes: 8             # the session's time, not the 20-25 min planned (see above)
checkpoint_freq_steps: 20000
eval: {freq_steps: 20000, episodes: 20, seed: 10000}
