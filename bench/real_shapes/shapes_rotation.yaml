# Vertices marked by hand on the shapes_rotation excerpt (the marks are ours; the data is not,
# and is not in this repository).
dataset: "The Event Camera Dataset (Mueggler et al., IJRR 2017), DAVIS240C, shapes_rotation"
excerpt: "30,000 events, t = 43.499029 .. 43.605033 s, dataset/shapes_rotation/events.txt"
source: https://github.com/pbideau/Event-ST-PPP
licence: "the data: CC BY-NC-SA 4.0 (the source repository's LICENSE.md); these marks: the project's"
marked_on:
  last_events: 2500  # the excerpt's last 2,500 events: t = 43.596982 .. 43.605033 s (8.1 ms)
  image: >-
    event image of that window (ON red, OFF blue), crops enlarged 8 times under a 5 px grid;
    each vertex put where the two edges' bands meet, at the middle of the band (2-4 px wide:
    the camera turns about its optical axis, so the blur grows away from the view's centre)
  accuracy_px: 2  # estimated; 3 for the star and the heart
  pixels: raw (distorted), x right, y down, integer at a pixel's centre (as the pipeline's)
shapes:
  triangle: [[172, 105.5], [205, 113], [180.5, 137]]
  star: [[135, 10], [159, 7.5], [166, 24], [147, 39], [129.5, 30]]  # the 5 tips only
  heart: [[103.5, 153], [103, 136.5]]  # its tip and its notch (the lobes are round)
unmarked: >-
  no vertex: the ellipse at (66, 80), the circle at (228, 22) cut by the view, the edges of shapes
  cut by the view's borders (top, right, bottom); the star's 5 inner vertices
