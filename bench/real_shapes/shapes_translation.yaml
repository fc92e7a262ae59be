# Polygon vertices marked by hand on the shapes_translation excerpt (the marks are ours; the data
# is not, and is not in this repository).
dataset: "The Event Camera Dataset (Mueggler et al., IJRR 2017), DAVIS240C, shapes_translation"
excerpt: "30,000 events, t = 51.980787 .. 52.026841 s, dataset/shapes_translation/events.txt"
source: https://github.com/pbideau/Event-ST-PPP
licence: "the data: CC BY-NC-SA 4.0 (the source repository's LICENSE.md); these marks: the project's"
marked_on:
  last_events: 2500  # the excerpt's last 2,500 events: t = 52.022583 .. 52.026841 s (4.3 ms)
  image: >-
    event image of that window (ON red, OFF blue), crops enlarged 8-10 times under a 5 px grid;
    each vertex put where the two edges' bands meet, at the middle of the band (about 2 px wide
    at the ~500 px/s image speed here): so the marks hold at about 2 ms before the excerpt's end
  accuracy_px: 2  # estimated; 3 for the star, whose 28 px outline is blurred
  pixels: raw (distorted), x right, y down, integer at a pixel's centre (as the pipeline's)
shapes:
  triangle: [[67, 84.5], [55.5, 109], [81, 108.5]]
  rectangle: [[94, 127.5], [144, 110], [151, 124.5], [99.5, 143]]
  star: [[102, 10.5], [116, 18], [108, 33], [89.5, 32.5], [88, 17.5]]  # the 5 tips only
  l_shape: [[5, 58.5], [12.5, 58.5], [12.5, 68], [24, 68], [24, 79.5], [4.5, 79.5]]
  quadrilateral: [[5, 149], [24.5, 156], [23.5, 170], [4.5, 161]]  # bottom left
  partial_polygon: [[220.5, 60.5], [233, 60.5]]  # right edge, cut by the view: its 2 clear vertices
unmarked: >-
  no vertex: the ellipse at (22, 15), the circles at (150, 68) and (203, 158), the curved shape
  at (183, 10) cut by the top of the view; the star's 5 inner vertices (about 10 px from its tips,
  the heat-map's peak window: not resolvable here)
