# The scripted controller as a demonstrator for cloning pick and place: it starts lowering
# the held object once within 5 mm of the target (the default: 1 mm), centring on the target
# as it lowers. A student cannot hold the cups within 1 mm over the target; with the
# default's threshold it learns to hover at the carry height until it does, and never lowers
# (bc_place_v1_features_held, docs/learning.md). For configs/train/bc_place_v1_features_held.yaml.
carry_tolerance_m: 0.005
