# Imitation from the event surfaces alone: the student sees the SAE, SACE and SAVE (80 x 60,
# area-averaged) and the arm's own entries ("proprioception": where the cups are, the last
# action, the search's next waypoint), never the perception features; the scripted EBVS
# controller, which reads the features, labels its demonstrations and, in DAgger, the
# student's own states. The student is PPO's MultiInputPolicy (NatureCNN + MLP).
# The demonstrations (DART: the twist executed with noise, the expert's own action kept):
#   ebvs-record --policy ebvs --env ebvs_gym/EBVSReach-v1 --episodes 60 --shape all
#     --obs-mode dict --surface-size 80 60 --seed 100000 --action-noise 0.1
#     --out reach-v1-dart-dict80
env_id: ebvs_gym/EBVSReach-v1
obs_mode: dict
obs_keys: [surfaces, proprioception]
env_config:
  observation: {surface_size: [80, 60]}
algo: ppo
policy: MultiInputPolicy
policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
normalize: {}
pretrain:
  dataset: ebvs/reach-v1-dart-dict80-v0
  epochs: 30
  batch_size: 128
  learning_rate: 1.0e-3
  validation_fraction: 0.1
  dagger_rounds: 3
  dagger_episodes: 30
n_envs: 1
vec_env: dummy
total_steps: 0               # imitation only
eval: {freq_steps: 10000, episodes: 30, seed: 10000}
