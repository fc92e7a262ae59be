# A textured workbench (issue 26): the table top (and the floor) carry a seeded random
# pattern of 5 mm features at a Michelson contrast of 0.3, so the moving camera sees events
# wherever it looks, not only at the object's edges. Composable: --config textured over v0's
# or v1's defaults, or with another scene preset.
scene:
  table:
    texture:
      kind: noise        # or wood: parallel rings bent along the grain
      contrast: 0.3      # (max - min) / (max + min) of the image: a worn workbench
      scale_m: 0.005     # the features' size (the wood's ring spacing)
# Both of v1's render speed-ups assume a plain table (events only at the object's edges and
# the table's border): off, and a config that turns them on with a texture is refused.
sampling:
  skip_empty_views: false
  render_object_region: false
