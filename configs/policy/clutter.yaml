# The controller among distractors (configs/env/clutter.yaml): once it loses the object it goes
# on with the sweep it left, instead of starting a new one where the camera is: an object lost
# at the view's border would otherwise restart the sweep there again and again.
# ebvs-eval --policy ebvs:clutter --config clutter
resume_sweep: true
# And once lost, sweep on for 2 s before reaching for anything again: a distractor seen in
# part at the view's edge, reached for and dropped when it shows whole, would pull the camera
# back to it again and again.
sweep_on_after_loss_s: 2.0
# And while the object is out of sight in a reach, keep the last twist instead of standing
# still: a partial view's corner that faded when the sweep stopped would stay faded.
coast_while_unseen: true
# And at the sweep's lane ends, let the view pass the objects' region by 6 cm, more than the
# prisms' circumradius (about 5 cm): an object centred at the border is then seen whole
# instead of a corner at a time (dev seeds 2000: its 2 border objects found; docs/harder_world.md).
sweep_past_border_m: 0.06
