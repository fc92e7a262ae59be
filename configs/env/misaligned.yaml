# The camera sits 6 mm off where the robot believes (the paper's "skewed positioning of the
# camera with respect to the centre of the vacuum grippers"): the desired point p_cc is
# computed from the nominal mount, so the error shows in the grasp.
scene:
  camera:
    offset_from_cups_m: [0.064, 0.0045, -0.10]   # nominal [0.06, 0.0, -0.10]
observation:
  calibrated_cups_offset_m: [0.0, 0.06, 0.10]    # the nominal cups' centre in the camera frame
