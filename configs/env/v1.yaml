# The defaults of the v1 envs (EBVSReach-v1, EBVSPick-v1): what the learners of v0 lacked,
# as measured (docs/learning.md, Learning on v0). Other presets and a user's config are laid over it.
control_period_s: 0.1          # a decision every 0.1 s: 200 (Reach) or 300 (Pick) per episode
action:
  reference: cups              # turning about the cups does not move them
sampling:
  skip_empty_views: true       # no frames while neither the object nor a table border can show
  render_object_region: true   # over the plain table, render only the object's image box
observation:
  goal: true                   # the goal in the action's frame, the last action, the time
  proprioception: true         # "dict" adds the arm's entries alone: for a surfaces learner
task:
  cups_touching_table_fail: false   # a compliant cup on the table is a missed descent, no crash
  reward_scheme: cost
  distance_weight: 0.1
  precision_weight: 0.1
  alignment_weight: 0.1
  height_weight: 0.05
  stage_weight: 0.1
  success_bonus: 10.0
  failure_penalty: 300.0       # more than any episode of step costs (at most 0.95 x 300 steps)
  # Reach's success: the pose region where a straight descent grasps >= 95 % of the time on
  # every shape (bench/bench_grasp_tolerance.py, 2026-12-17: 100 % up to 15 mm and 30 deg)
  reach_position_tolerance_m: 0.015
  reach_angle_tolerance_deg: 30.0
  reach_hold_s: 0.2
