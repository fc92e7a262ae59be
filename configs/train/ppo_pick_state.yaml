# The upper bound on the pick task: PPO with the privileged true object pose.
env_id: ebvs_gym/EBVSPick-v0
obs_mode: state
env_preset: learning        # the reward weights for learning (configs/env/learning.yaml)
algo: ppo
policy: MlpPolicy
algo_kwargs: {n_steps: 1024, batch_size: 256, n_epochs: 10, learning_rate: 3.0e-4, gamma: 0.995}
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh, log_std_init: -0.5}
n_envs: 2
vec_env: subproc
total_steps: 2000000
checkpoint_freq_steps: 50000
eval: {freq_steps: 100000, episodes: 15, seed: 10000}
