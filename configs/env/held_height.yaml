# The held block in the observations (`ebvs_gym.envs.features.HELD`): while the cups hold the
# object, how far they are above their height when they attached, from the arm's memory of
# its own grasp: the held object's bottom over the table. The scripted controller lowers
# until that reaches 0 before it releases; without it no features entry says when a lowered
# object touches down. For configs/train/bc_place_v1_features_held.yaml.
observation:
  held_height: true
