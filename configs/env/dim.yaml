# Dimmer light: a quarter of the default diffuse and ambient light, so the photoreceptor
# low-pass and the lin-log response of dark pixels matter.
scene:
  render: {light_diffuse: 0.2, light_ambient: 0.08}
