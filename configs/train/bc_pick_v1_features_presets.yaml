# The events student of bc_pick_v1_features, cloned from demonstrations of the harder world
# too (issue 26): the v1 controller's clean and DART episodes on the plain table, under
# `textured` and under `flicker` (15 per shape each; the controller picks 98-100 % there),
# each recording in its own dataset (a preset's env spec differs: minari combine refuses
# them; pretrain.extra_datasets clones them beside). Not `clutter`: the controller picks 55 %
# among distractors, and a student would clone its failures.
#   ebvs-record --policy ebvs --env ebvs_gym/EBVSPick-v1 --episodes 15 --shape all
#     --obs-mode features --seed 100000 [--config textured|flicker] [--action-noise 0.1]
#     --out pick-v1-{plain,textured,flicker}-{clean,dart}-features
env_id: ebvs_gym/EBVSPick-v1
obs_mode: features
algo: ppo
policy: MlpPolicy
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
normalize: {}
pretrain:
  dataset: ebvs/pick-v1-plain-clean-features-v0
  extra_datasets:
    - ebvs/pick-v1-plain-dart-features-v0
    - ebvs/pick-v1-textured-clean-features-v0
    - ebvs/pick-v1-textured-dart-features-v0
    - ebvs/pick-v1-flicker-clean-features-v0
    - ebvs/pick-v1-flicker-dart-features-v0
  epochs: 40
  batch_size: 256
  learning_rate: 1.0e-3
  validation_fraction: 0.1
  dagger_rounds: 0
n_envs: 1
vec_env: dummy
total_steps: 0               # imitation only
eval: {freq_steps: 10000, episodes: 30, seed: 10000}
