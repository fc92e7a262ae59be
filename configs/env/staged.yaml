# A staged dense reward for RL on the v1 ids (laid over v1's defaults, robosuite's Lift style):
# every step pays (>= 0), each stage more than the one before, so that the descent the cost
# scheme punishes (its failure penalty of 300 outweighed every step it would save: PPO from
# the state hovered) pays its way down. Pick before the cups attach: nearness of the cups'
# centre to the top-face centre in 3-D (0.4, linear over the workspace and sharp within
# 2 cm: the descent pays as the approach does), alignment (0.1) and each cup's contact (0.1
# each): at most 0.7; attached: 0.8 and the lift's share of 1.2, from 0.7 to 2.0. The lift
# is worth more than the hold (with 0.2, PPO held the object on the table for 200 steps and
# never lifted it) and is signed: cups pressing the object into the table (it sinks a few
# millimetres) cost, so the first millimetre up pays (with the lift clipped at 0, two steps up
# paid nothing and PPO went on pressing). Reach: the planar nearness and alignment. A failure ends the episode and
# forfeits the rest of its pay; success pays 600, what the rest of an episode could (300
# steps x at most 2), so finishing always pays most. Metrics and success do not change.
task:
  reward_scheme: staged
  distance_weight: 0.4
  precision_weight: 0.0
  alignment_weight: 0.1
  contact_weight: 0.2
  stage_weight: 0.8
  lift_weight: 1.2
  success_bonus: 600.0
  failure_penalty: 0.0
