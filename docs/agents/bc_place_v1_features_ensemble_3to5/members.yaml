# The mean action of bc_place_v1_features seeds 3, 4 and 5 (the same recipe and
# demonstrations as the shipped seeds): the second and third ensemble of three, so that the
# ensemble's figure has three seeds too (docs/learning.md, "Three students, one action").
members:
  - ppo:../bc_place_v1_features_seed3/best_model.zip
  - ppo:../bc_place_v1_features_seed4/best_model.zip
  - ppo:../bc_place_v1_features_seed5/best_model.zip
