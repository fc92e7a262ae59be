# The mean action of the three bc_place_v1_features seeds as shipped (the same recipe, seeds
# 2, 0 and 1): one student alone picks and places 47-82 % of the 60 seeded episodes, their
# mean 82 % (docs/learning.md, "Three students, one action").
#   ebvs-eval --policy ensemble:docs/agents/bc_place_v1_features_ensemble/members.yaml \
#     --env ebvs_gym/EBVSPickAndPlace-v1 --episodes 20 --shape all --seed 0
members:
  - ppo:../bc_place_v1_features/best_model.zip
  - ppo:../bc_place_v1_features_seed0/best_model.zip
  - ppo:../bc_place_v1_features_seed1/best_model.zip
