# The mean action of six cloned students, the second of three such ensembles: seeds 3, 4 and 5
# of bc_place_v1_features.yaml's recipe on the controller's demonstrations, and the same seeds
# on the demonstrations of configs/policy/place_teacher.yaml (pretrain.dataset=
# ebvs/place-v1-teacher-mixed-features-v0; docs/learning.md, "A teacher, and six students").
#   ebvs-eval --policy ensemble:docs/agents/bc_place_v1_features_ensemble6_3to5/members.yaml \
#     --env ebvs_gym/EBVSPickAndPlace-v1 --episodes 20 --shape all --seed 0
members:
  - ppo:../bc_place_v1_features_seed3/best_model.zip
  - ppo:../bc_place_v1_features_seed4/best_model.zip
  - ppo:../bc_place_v1_features_seed5/best_model.zip
  - ppo:../bc_place_v1_features_teacher_seed3/best_model.zip
  - ppo:../bc_place_v1_features_teacher_seed4/best_model.zip
  - ppo:../bc_place_v1_features_teacher_seed5/best_model.zip
