# Imitation from events only: behaviour cloning of the scripted EBVS controller on
# EBVSPick-v1 from the perception features (no ground truth at any time). The student is
# PPO's MLP policy, so `ebvs-eval --policy ppo:...` loads it and PPO can fine-tune it.
# The demonstrations are DART's: the env executes the expert's twist with noise (0.1 of full
# scale) and the dataset keeps the expert's own action, so they show the corrections of the
# v1 controller's closed-loop descent that a drifting student needs. No DAgger: shadowing
# labels a student's states with the expert's phase machine, which follows the student's
# episode only loosely (open-loop descent, 2026-12-17: 90 % of 20 episodes, then 5 % and 0 %
# after one and two rounds).
#   ebvs-record --policy ebvs --env ebvs_gym/EBVSPick-v1 --episodes 50 --shape all
#     --obs-mode features --seed 100000 --action-noise 0.1 --out pick-v1-dart-features
env_id: ebvs_gym/EBVSPick-v1
obs_mode: features
algo: ppo
policy: MlpPolicy
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
normalize: {}
pretrain:
  dataset: ebvs/pick-v1-dart-features-v0
  epochs: 40
  batch_size: 256
  learning_rate: 1.0e-3
  validation_fraction: 0.1
  dagger_rounds: 0
n_envs: 1
vec_env: dummy
total_steps: 0               # imitation only
eval: {freq_steps: 10000, episodes: 30, seed: 10000}
