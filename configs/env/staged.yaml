# A staged dense reward for RL on the v1 ids (laid over v1's defaults, robosuite's Lift style):
# every step pays (>= 0), each stage more than the one before, so that the descent the cost
# scheme punishes (its failure penalty of 300 outweighed every step it would save: PPO from
# the state hovered) pays its way down. Pick before the cups attach: nearness (0.3, linear
# over the workspace and sharp within 2 cm), alignment (0.1), the descent (0.2, only over the
# object) and each cup's contact (0.1): at most 0.7; attached: 0.8 and the lift's share
# (0.2): at least 0.8. A failure ends the episode and forfeits the rest of its pay; success
# pays 300, what the rest of an episode could (300 steps x at most 1), so finishing always
# pays most. Metrics and success do not change.
task:
  reward_scheme: staged
  distance_weight: 0.3
  precision_weight: 0.0
  alignment_weight: 0.1
  height_weight: 0.2
  contact_weight: 0.1
  stage_weight: 0.8
  lift_weight: 0.2
  success_bonus: 300.0
  failure_penalty: 0.0
