# A memory-equipped agent (sb3-contrib's RecurrentPPO, LSTM) for the partially observed
# pick task: the object is often out of view, so what was seen must be remembered.
env_id: ebvs_gym/EBVSPick-v0
obs_mode: features
env_preset: learning        # the reward weights for learning (configs/env/learning.yaml)
algo: recurrentppo
policy: MlpLstmPolicy
algo_kwargs:
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.995
policy_kwargs:
  lstm_hidden_size: 128
  net_arch: [128]
n_envs: 2
vec_env: subproc
total_steps: 3000000
checkpoint_freq_steps: 50000
eval: {freq_steps: 100000, episodes: 15, seed: 10000}
