# A harder sensor: v2e's "noisy" pixel (threshold mismatch 0.05, photoreceptor cut-off 30 Hz,
# leak 0.1 Hz, shot noise 5 Hz per pixel: about 200 k noise events/s on 240 x 180) and a few
# hot pixels, as DVSConfig.preset("noisy").
dvs:
  threshold_mismatch_sigma: 0.05
  photoreceptor_cutoff_hz: 30.0
  leak_rate_hz: 0.1
  shot_noise_rate_hz: 5.0
  hot_pixel_fraction: 0.0001
  hot_pixel_rate_hz: 100.0
