# The env's action limits for servoing at 0.5 m/s (the defaults scaled by 0.5 / 0.15), for the
# controller of configs/policy/fast.yaml: ebvs-eval --policy ebvs:configs/policy/fast.yaml
# --config fast. The event camera renders more frames per step to keep its one-pixel bound.
action:
  max_planar_speed_m_s: 0.5
  max_axial_speed_m_s: 0.333333
  max_angular_speed_rad_s: 2.0
