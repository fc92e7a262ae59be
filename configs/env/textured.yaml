# A textured workbench (issue 26): the table top (and the floor) carry a seeded random
# pattern of 5 mm features, its levels spread evenly over a Michelson contrast of 0.2, so the
# moving camera fires events wherever it looks (about 2.7 % of the pixels a pixel of image
# motion), not only at the object's edges. Composable: --config textured over v0's or v1's
# defaults, or with another scene preset.
scene:
  table:
    texture:
      kind: noise        # or wood: parallel rings bent along the grain
      contrast: 0.2      # (max - min) / (max + min) of the image: a worn workbench
      scale_m: 0.005     # the features' size (the wood's ring spacing)
# Both of v1's render speed-ups assume a plain table (events only at the object's edges and
# the table's border): off, and a config that turns them on with a texture is refused.
sampling:
  skip_empty_views: false
  render_object_region: false
# A texture's corners come and go as the camera moves: a peak of the corner heat-map must
# gather twice the paper's evidence (0.7) before it counts, or exploring chases them.
perception:
  heatmap:
    peak_threshold: 1.4
  # With clutter's grouping (textured+clutter): the texture fires both polarities along an
  # object's sides, so its outline's polarity tells no shade; no group is refused for it (the
  # white sheets still pass: 83 % refusing, 88 % not).
  grouping:
    max_contrast_disagreement: 1.0
