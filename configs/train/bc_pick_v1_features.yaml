# Imitation from events only: behaviour cloning of the scripted EBVS controller on
# EBVSPick-v1 from the perception features (no ground truth at any time). The student is
# PPO's MLP policy, so `ebvs-eval --policy ppo:...` loads it and PPO can fine-tune it.
# The demonstrations mix two recordings of the v1 controller (its descent is closed loop):
# clean episodes, which show when to descend, and DART episodes (the twist executed with
# noise, the expert's own action kept), which show the corrections a drifting student needs.
# Measured (2026-12-17, 30 evaluation episodes): clean alone 97 % but grasps 13 mm off; DART
# alone 6 mm off but slow, 67 % (43 % of 30 seeded episodes, the rest out of time). No
# DAgger: shadowing labels the student's states with the expert's phase machine, which
# follows the student's episode only loosely (open-loop descent: 90 % of 20 episodes, then
# 5 % and 0 % after one and two rounds).
#   ebvs-record --policy ebvs --env ebvs_gym/EBVSPick-v1 --episodes 50 --shape all
#     --obs-mode features --seed 100000 --out pick-v1-closed-features
#   ebvs-record ... (the same) --action-noise 0.1 --out pick-v1-dart-features
#   minari combine ebvs/pick-v1-closed-features-v0 ebvs/pick-v1-dart-features-v0
#     --dataset-id ebvs/pick-v1-mixed-features-v0
env_id: ebvs_gym/EBVSPick-v1
obs_mode: features
algo: ppo
policy: MlpPolicy
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
normalize: {}
pretrain:
  dataset: ebvs/pick-v1-mixed-features-v0
  epochs: 40
  batch_size: 256
  learning_rate: 1.0e-3
  validation_fraction: 0.1
  dagger_rounds: 0
n_envs: 1
vec_env: dummy
total_steps: 0               # imitation only
eval: {freq_steps: 10000, episodes: 30, seed: 10000}
