# The paper's proposed remedy for lost corners ("a filtering mechanism that determines the most
# reliable corners for EBVS tracking based on the camera's velocity vector", its Discussion):
# a corner the current image motion is expected to silence (heading across the motion, or
# trailing straight behind it) fails no tracking check, so its silence costs no N_switch; a
# strong peak outside the tracked corners' polygon (a vertex come into view or out of silence)
# joins the tracking instead of failing its check.
perception:
  tracking:
    velocity_aware: true
