# The scripted controller at 0.5 m/s, every speed of the default scaled by 0.5 / 0.15 (the
# contact speed kept): with configs/env/fast.yaml (the env's action limits scaled alike),
#   ebvs-eval --policy ebvs:configs/policy/fast.yaml --config fast
# picks 60/60 seeded Pick-v0 episodes with a 1.5 mm mean grasp error in 5.4 s on average
# (the default: 14.5 s; bench/bench_servo_speed.py, docs/results.md "How fast EBVS can go").
explore_speed_m_s: 0.5
explore_slow_speed_m_s: 0.133333
reach_speed_m_s: 0.5
align_speed_rad_s: 1.333333
descend_speed_m_s: 0.333333
approach_speed_m_s: 0.1
lift_speed_m_s: 0.266667
