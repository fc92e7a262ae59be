# The staged dense reward (staged.yaml) for EBVSPickAndPlace-v1: the same weights, and a
# success that pays what the rest of one of its 500-step episodes could (500 x at most 2.0;
# staged.yaml's 600 is for Pick's 300). Picking pays as in staged Pick, carrying 0.8 plus a
# third of 1.2 each for the lift (signed, as staged Pick's: pressing costs), the nearness to
# the target and the lowering at it, the object released on the target 2.0. Laid over the
# place id's defaults as any preset.
task:
  reward_scheme: staged
  distance_weight: 0.4
  precision_weight: 0.0
  alignment_weight: 0.1
  contact_weight: 0.2
  stage_weight: 0.8
  lift_weight: 1.2
  success_bonus: 1000.0
  failure_penalty: 0.0
