# The mean action of six cloned students, the first of three such ensembles: seeds 0, 1 and 2
# of bc_place_v1_features.yaml's recipe on the controller's demonstrations, and the same seeds
# on the demonstrations of configs/policy/place_teacher.yaml (pretrain.dataset=
# ebvs/place-v1-teacher-mixed-features-v0; docs/learning.md, "A teacher, and six students").
#   ebvs-eval --policy ensemble:docs/agents/bc_place_v1_features_ensemble6/members.yaml \
#     --env ebvs_gym/EBVSPickAndPlace-v1 --episodes 20 --shape all --seed 0
members:
  - ppo:../bc_place_v1_features_seed0/best_model.zip
  - ppo:../bc_place_v1_features_seed1/best_model.zip
  - ppo:../bc_place_v1_features/best_model.zip
  - ppo:../bc_place_v1_features_teacher_seed0/best_model.zip
  - ppo:../bc_place_v1_features_teacher_seed1/best_model.zip
  - ppo:../bc_place_v1_features_teacher_seed2/best_model.zip
