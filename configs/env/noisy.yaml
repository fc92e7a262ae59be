# A harder sensor: v2e's "noisy" pixel (threshold mismatch 0.05, photoreceptor cut-off 30 Hz,
# leak 0.1 Hz, shot noise 5 Hz per pixel: about 200 k noise events/s on 240 x 180) and a few
# hot pixels: the event model's own preset, named (its numbers live in DVSConfig.preset).
dvs: noisy
