# The pick-and-place task's own defaults (EBVSPickAndPlace-v1 lays it over v1): the place
# target block in the observations (the target on the table relative to the cups, in the
# action's frame: the robot knows where to put the object), and a failure dearer than any of
# its longer episodes of step costs (500 steps x at most 1.05). Only an env with a place
# target takes it (on Pick or Reach it is refused, naming the id).
observation:
  place_target: true
task:
  failure_penalty: 600.0
