# PPO on EBVSReach-v0 from the event surfaces, downsampled 240x180 -> 64x48 (area averaging)
# so NatureCNN trains quickly (SB3 needs at least 36 x 36).
env_id: ebvs_gym/EBVSReach-v0
obs_mode: surfaces
env_preset: learning        # the reward weights for learning (configs/env/learning.yaml)
env_config:
  observation: {surface_size: [64, 48]}
algo: ppo
policy: CnnPolicy
algo_kwargs:
  n_steps: 512
  batch_size: 128
  n_epochs: 4
  learning_rate: 2.5e-4
  ent_coef: 0.0
policy_kwargs:
  normalize_images: true
n_envs: 2
vec_env: subproc
frame_stack: 1
total_steps: 2000000
checkpoint_freq_steps: 50000
eval: {freq_steps: 50000, episodes: 20, seed: 10000}
