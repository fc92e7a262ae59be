# The paper's setting, spelled out (these are also the defaults in code): DAVIS240C with a
# 4.5 mm lens, v2e's default pixel, eHarris N = 20 in a 9 x 9 patch with HC_th = 5, the
# heat-map of Eqs. 6-7, tracking re-checked every 0.3 s, C_th = 3.
scene:
  camera: {width: 240, height: 180, focal_length_px: 243.0}
  working_height_m: 0.5
dvs:
  contrast_threshold_on: 0.2
  contrast_threshold_off: 0.2
  threshold_mismatch_sigma: 0.03
  refractory_us: 500
perception:
  detector:
    name: eharris
    eharris: {queue_size: 20, threshold: 5.0, harris_k: 0.04}
  save: {contiguity_threshold: 3}
control_period_s: 0.02
