# Past the controller, from events (issue 23, part 2): residual RL on the scripted EBVS
# controller. The agent sees v1's features (events and the arm, no ground truth) and the
# controller's next action, and adds a bounded correction to it (policies/residual.py):
# executed = clip(controller + 0.5 x residual, -1, 1), v1's action limits. A residual of zero
# is the controller, to the digit; what makes the agent faster must be learned.
# v1's cost scheme pays for finishing sooner (every step costs); the grasp term
# (task.grasp_error_weight, per mm of e_grasp at the attach) keeps it precise.
env_id: ebvs_gym/EBVSPick-v1
obs_mode: features
env_config:
  task: {grasp_error_weight: 1.0}
residual: {base: ebvs, scale: 0.5}
algo: ppo
policy: MlpPolicy
algo_kwargs:
  n_steps: 256           # per env: 512 transitions per update with 2 envs
  batch_size: 128
  n_epochs: 5
  learning_rate: 1.0e-4  # small steps: at 3e-4 the mean residual drifted from zero faster than
  target_kl: 0.01        # its returns taught it, and success fell to 60-70 % in 10 updates
  gamma: 0.99            # a pick takes about 150 decisions of 0.1 s
  gae_lambda: 0.95
  clip_range: 0.1
# A small initial spread (0.1, x 0.5: 5 % of each axis's range): the base already picks, the
# agent explores around it. At 15 % (log_std_init -1.2) the reach's centring rarely held and a
# third of the training episodes failed from the first update (measured, 2026-12-24).
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh, log_std_init: -2.3}
n_envs: 2
vec_env: dummy           # three seeds share the 2 cores: one process each
normalize: {}
total_steps: 400000
budget_minutes: 75
checkpoint_freq_steps: 10240
eval: {freq_steps: 10240, episodes: 10, seed: 10000}
