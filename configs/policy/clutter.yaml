# The controller among distractors (configs/env/clutter.yaml): once it loses the object it goes
# on with the sweep it left, instead of starting a new one where the camera is: an object lost
# at the view's border would otherwise restart the sweep there again and again.
# ebvs-eval --policy ebvs:clutter --config clutter
resume_sweep: true
