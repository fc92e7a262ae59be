# The upper bound on the pick task: PPO with the privileged true object pose.
env_id: ebvs_gym/EBVSPick-v0
obs_mode: state
# Reward weights as ppo_reach_features.yaml: the env's defaults make a failure cheaper than a search.
env_config:
  task: {distance_weight: 0.1, alignment_weight: 0.1, success_bonus: 10.0, failure_penalty: 50.0}
algo: ppo
policy: MlpPolicy
algo_kwargs: {n_steps: 1024, batch_size: 256, n_epochs: 10, learning_rate: 3.0e-4, gamma: 0.995}
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh, log_std_init: -0.5}
n_envs: 2
vec_env: subproc
total_steps: 2000000
checkpoint_freq_steps: 50000
eval: {freq_steps: 100000, episodes: 15, seed: 10000}
