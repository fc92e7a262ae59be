# The velocity-aware perception whole: the tracking check expects the silence of the corners
# the motion is expected to silence and takes in the vertices it lacks (velocity_aware.yaml),
# and the corners reported are completed by those of the newest events' outline,
# motion-compensated along the hint, which recovers the corners the motion silences
# (ebvs_gym.perception.outline).
perception:
  tracking:
    velocity_aware: true
  outline:
    enabled: true
