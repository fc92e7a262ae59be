# v1's observation without its memory blocks (observation.goal: false drops the goal estimate
# carried while the object is out of view, the last action and the time, and the search's next
# waypoint): only the current step's perception and proprioception, 42 features. For the
# memory experiment of configs/train/bc_reach_v1_features_{memoryless,stack4}.yaml.
observation:
  goal: false
