# Issue 26's clutter: two to four distractors beside the object on every reset (prisms of the
# other registered shapes, dark as the objects; cans; white sheets of paper), drawn from the
# task's stream after the object (a seed's object is the plain scene's), clear of it and of
# each other by 4 cm (scene.clutter, ebvs_gym.sim.distractors). Suction on with a cup on a
# distractor ends the episode: info["failure"] == "wrong_object". Perception groups the corners
# into objects and keeps the named shape's (perception.grouping, ebvs_gym.perception.grouping).
# The controller for it: ebvs-eval --policy ebvs:clutter --config clutter (95 % of Pick-v0's
# 60 seeded episodes: docs/harder_world.md says what fails).
scene:
  clutter:
    slots: 4                   # bodies in the model; a reset places count_range of them
    count_range: [2, 4]
perception:
  grouping:
    enabled: true              # corners grouped into objects, the task's shape chosen
    strict_target: true        # no object rather than one that cannot be the named shape
    # An open group in full view (a kite's or a pentagon's four corners of five: a distractor's
    # part that never closes) only on the object last seen closed (dev seeds 2000: 90 -> 95 %,
    # its 4 wrong objects gone; docs/harder_world.md).
    confirm_margin_px: 5
  tracking:
    # The paper's proposed remedy (velocity_aware.yaml): turning slowly over the object in
    # its alignment, a corner fires a few events per re-check and failed it; lost there, the
    # controller swept on past the object among the distractors (83 -> 90 %).
    velocity_aware: true
observation:
  # v1's search block: its sweep's view passes the objects' region by 6 cm at the lane ends, as
  # the v0 controller's does (configs/policy/clutter.yaml): an object centred at the border is
  # seen whole (Pick-v1 seeds 1 and 8 timed out there).
  search_past_border_m: 0.06
