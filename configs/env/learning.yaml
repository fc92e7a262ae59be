# Dense-reward weights for learning agents (every config under configs/train/ uses them).
# The env's defaults pay -|d| / 0.1 m a step and only -5 for a failure, so ending an episode
# by hitting the table beats a long search. Ten times smaller distance and alignment terms and
# a failure penalty of 50 make every failure worse than any search. Metrics do not change.
task:
  distance_weight: 0.1
  alignment_weight: 0.1
  success_bonus: 10.0
  failure_penalty: 50.0
