# bc_place_v1_features.yaml's recipe with the held block in the features (64: its 62 and
# configs/env/held_height.yaml's two entries, the cups' height over theirs at the grasp, from
# the arm's memory). That student's failures mostly held the object over the target to the
# time limit: no entry said when the lowered object touched down, which is what the
# controller's release waits for. Demonstrations recorded with the block:
#   ebvs-record --policy ebvs --env ebvs_gym/EBVSPickAndPlace-v1 --episodes 50 --shape all
#     --obs-mode features --seed 100000 --config held_height --out place-v1-held-clean-features
#   ebvs-record ... (the same) --action-noise 0.1 --out place-v1-held-dart-features
#   minari combine ebvs/place-v1-held-clean-features-v0 ebvs/place-v1-held-dart-features-v0
#     --dataset-id ebvs/place-v1-held-mixed-features-v0
env_id: ebvs_gym/EBVSPickAndPlace-v1
obs_mode: features
env_preset: held_height
algo: ppo
policy: MlpPolicy
policy_kwargs: {net_arch: [512, 512], activation_fn: tanh}
normalize: {}
pretrain:
  dataset: ebvs/place-v1-held-mixed-features-v0
  epochs: 80
  batch_size: 256
  learning_rate: 1.0e-3
  validation_fraction: 0.1
  switch_weight: 10.0       # each switch of the suction (the grasp, the release) counts 10 times
  dagger_rounds: 0
n_envs: 1
vec_env: dummy
total_steps: 0               # imitation only
eval: {freq_steps: 10000, episodes: 10, seed: 10000}  # a check only: ebvs-eval's 60 seeded episodes measure it
