# Past the controller, from events (issue 23, part 2): residual RL on the scripted EBVS
# controller (its defaults). The agent sees v1's features (events and the arm, no ground
# truth) and the controller's next action, and learns a speed for it, one gain for every axis
# (policies/residual.py, "speed"): executed = clip(controller x (1 + 0.9 r), -1, 1) within
# v1's action limits, r in [-1, 1]: the controller's directions and signs kept. A residual of
# zero is the controller, to the digit; what makes the agent faster must be learned.
# Why a gain, not a sum: an additive residual (scale 0.5, PPO as below with 5 % exploration)
# learned nothing in 50 k steps per seed, three seeds (time to grasp 12.3-13.1 s against the
# controller's 12.5 on the evaluation seeds, grasp error 3.3 -> 5.5 mm): any bias it added
# moved the controller's set points (2.5 mm at the object for 5 % of the planar range, which
# its centring test of 1.5 px never passes). A gain cannot push where the controller
# commands nothing. A gain per axis ("multiplicative", scale 1, 30 % exploration) did not
# learn either in 50-60 k steps (12.2-13.1 s): its x and y gains drifted apart, turning the
# reach's direction, and the align's turn slowed. One gain keeps every direction. v1's cost scheme pays for finishing sooner (every step costs); the grasp
# term (task.grasp_error_weight, per mm of e_grasp at the attach) keeps it precise.
env_id: ebvs_gym/EBVSPick-v1
obs_mode: features
env_config:
  task: {grasp_error_weight: 1.0}
residual: {base: ebvs, mode: speed, scale: 0.9}
algo: ppo
policy: MlpPolicy
algo_kwargs:
  # 4096 transitions (about 27 episodes) per update: with 512 (3.5 episodes) the gain drifted
  # with the scenes' luck and every seed grew slower (12.5 -> 13.4-14.8 s, measured)
  n_steps: 2048          # per env, 2 envs
  batch_size: 256
  n_epochs: 10
  learning_rate: 3.0e-4
  target_kl: 0.02
  gamma: 0.99            # a pick takes about 150 decisions of 0.1 s
  gae_lambda: 0.95
  clip_range: 0.2
# Exploration of 30 % of the controller's speed: it never moves a set point.
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh, log_std_init: -1.2}
n_envs: 2
vec_env: dummy           # three seeds share the 2 cores: one process each
normalize: {}
total_steps: 400000
budget_minutes: 42
checkpoint_freq_steps: 10240
eval: {freq_steps: 10240, episodes: 10, seed: 10000}
