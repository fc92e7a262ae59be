# Mains lighting (issue 26): the light's intensity dips by 30 % at 100 Hz,
# m(t) = 1 - depth (1 - cos 2 pi f t) / 2, so the whole view fires events even while nothing
# moves, as a real DVS under fluorescent or LED light does. The event sensor renders at
# least 4 frames a flicker period (one every 2 ms substep), moving or still.
scene:
  render:
    flicker_hz: 100.0    # twice the 50 Hz mains frequency
    flicker_depth: 0.3   # 0 (steady) to 0.5: ln(1 / 0.7) = 0.36 of log intensity a period
sampling:
  flicker_frames_per_period: 4
