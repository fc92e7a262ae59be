# SAC on EBVSPick-v0 from features. 42 floats stacked 4 times are 672 B, stored twice (obs
# and next obs) per transition: the 3 M-transition buffer takes about 3.9 GiB, inside the
# 24 GiB (checked before start).
env_id: ebvs_gym/EBVSPick-v0
obs_mode: features
env_preset: learning        # the reward weights for learning (configs/env/learning.yaml)
algo: sac
policy: MlpPolicy
algo_kwargs:
  buffer_size: 3000000
  learning_starts: 10000
  batch_size: 256
  learning_rate: 3.0e-4
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
policy_kwargs:
  net_arch: [256, 256]
n_envs: 2
vec_env: subproc
frame_stack: 4               # a short memory of the perception features
total_steps: 2000000
checkpoint_freq_steps: 50000
eval: {freq_steps: 100000, episodes: 15, seed: 10000}
