# Mains lighting (issue 26): the light's intensity dips by 30 % at 100 Hz,
# m(t) = 1 - depth (1 - cos 2 pi f t) / 2, so the whole view fires events even while nothing
# moves, as a real DVS under fluorescent or LED light does: v2e's pixel settles to about
# 200 k events/s from a still camera (its noisy preset's 30 Hz photoreceptor damps all but the
# first period). The event sensor renders at least 4 frames a flicker period (one every 2 ms
# substep), moving or still, and the pixels see the lamp for a second before the episode.
scene:
  render:
    flicker_hz: 100.0    # twice the 50 Hz mains frequency
    flicker_depth: 0.3   # 0 (steady) to 0.5: ln(1 / 0.7) = 0.36 of log intensity a period
sampling:
  flicker_frames_per_period: 4
  flicker_settle_s: 1.0
