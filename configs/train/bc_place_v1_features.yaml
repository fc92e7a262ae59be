# Imitation from events only on the paper's whole task: behaviour cloning of the scripted
# EBVS controller on EBVSPickAndPlace-v1 from the perception features (62: v1's 58 and the
# place target block; no ground truth at any time). bc_pick_v1_features.yaml's recipe: clean
# episodes (when to descend, carry, lower, release) and DART episodes (the twist executed with
# noise, the expert's own action kept: the corrections a drifting student needs), combined.
# Seeds 100000-100049 per shape, far from the evaluation's 0-59 and training's 10000-10029.
#   ebvs-record --policy ebvs --env ebvs_gym/EBVSPickAndPlace-v1 --episodes 50 --shape all
#     --obs-mode features --seed 100000 --out place-v1-clean-features
#   ebvs-record ... (the same) --action-noise 0.1 --out place-v1-dart-features
#   minari combine ebvs/place-v1-clean-features-v0 ebvs/place-v1-dart-features-v0
#     --dataset-id ebvs/place-v1-mixed-features-v0
# Measured (2026-12-24, the 60 seeded episodes of ebvs-eval, 3 seeds), first with a 256 x 256
# MLP, 40 epochs and every transition weighed alike: a median of 55 %. The student carried and
# lowered onto the target, then lifted the object again with suction on instead of releasing
# it, until out of time: the release is one transition per demonstration (300 of 24,384 held
# ones; the episode ends a step later) in a state that looks like the one after the grasp,
# whose label is to lift. switch_weight weighs each switch of the suction 10 times: cloned
# alone (seed 0, the first 18 seeded episodes) 28 % then, with a 512 x 512 MLP for 80 epochs
# 83 % (22 % without the weight). This file's recipe, 3 seeds on the 60: 47 %, 82 %, 58 %
# (and 65 %, 80 %, 62 % with the loss rounded otherwise: the seeds' spread is wide; still
# short of 80 %; docs/learning.md, "Learned agents on pick and place").
env_id: ebvs_gym/EBVSPickAndPlace-v1
obs_mode: features
algo: ppo
policy: MlpPolicy
policy_kwargs: {net_arch: [512, 512], activation_fn: tanh}
normalize: {}
pretrain:
  dataset: ebvs/place-v1-mixed-features-v0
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
