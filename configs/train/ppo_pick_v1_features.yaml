# Pure RL from events on EBVSPick-v1: PPO from the perception features (no ground truth, no
# demonstrations), with VecNormalize; the budget beside imitation's is 90 min of this machine.
env_id: ebvs_gym/EBVSPick-v1
obs_mode: features
algo: ppo
policy: MlpPolicy
algo_kwargs:
  n_steps: 512           # per env: 1024 transitions per update with 2 envs
  batch_size: 256
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.99            # a pick takes 100-200 decisions of 0.1 s
  gae_lambda: 0.95
  clip_range: 0.2
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh, log_std_init: -0.5}
n_envs: 2
vec_env: subproc
normalize: {}
total_steps: 2000000
budget_minutes: 90          # the budget of the imitation runs on Pick-v1, demonstrations included
checkpoint_freq_steps: 20000
eval: {freq_steps: 20000, episodes: 15, seed: 10000}
