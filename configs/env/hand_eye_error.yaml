# The hand-eye calibration is 6 mm off, as `misaligned`'s mount, but the way a real robot's
# is: the robot moves, and computes p_cc with, the calibrated camera frame, while the sensor
# sees from 6 mm beside it. Unlike `misaligned` (which moves the frame the robot controls
# with the sensor), a turn about the cups then shows the error: see `ebvs-calibrate`.
scene:
  camera:
    sensor_offset_m: [0.0045, -0.004, 0.0]   # = misaligned's [0.004, 0.0045, 0] in the flange
