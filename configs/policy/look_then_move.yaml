# The scripted controller, faster and depth-free (ours; issue 23, docs/learning.md "Look,
# then move"): the reach servos the object onto the image centre, where the goal estimate
# does not depend on the object's drawn height, and the descent follows that estimate, kept
# in the world by the arm's kinematics, onto the object (servo_point); it lowers to 30 cm
# while it reaches and aligns, and takes the slack of four of its phases (the last 4 cm of
# the descent twice as fast, the align at v1's limit, centred for 2 steps, twice the reach's
# gain). On Pick-v1:
#   ebvs-eval --policy ebvs:look_then_move --env ebvs_gym/EBVSPick-v1 --episodes 20 --shape all
servo_point: image_centre
reach_lowering_speed_m_s: 0.1    # v1's vertical limit
reach_lowering_floor_m: 0.30
approach_speed_m_s: 0.06
contact_speed_m_s: 0.02
align_speed_rad_s: 0.6
centred_steps: 2
gain_per_s: 6.0
