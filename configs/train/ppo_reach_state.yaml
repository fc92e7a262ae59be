# The upper bound: PPO on EBVSReach-v0 with the privileged true object pose.
env_id: ebvs_gym/EBVSReach-v0
obs_mode: state
algo: ppo
policy: MlpPolicy
algo_kwargs: {n_steps: 1024, batch_size: 256, n_epochs: 10, learning_rate: 3.0e-4}
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
n_envs: 2
vec_env: subproc
total_steps: 1000000
checkpoint_freq_steps: 50000
eval: {freq_steps: 50000, episodes: 20, seed: 10000}
