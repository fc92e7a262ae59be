# The controller as a teacher for a student that sees no phase (a stateless policy cloned
# from its pick-and-place demonstrations): carry onto the target until within 10 mm instead
# of 1 mm, then lower, centring on the way down as the default does. The default's 1 mm
# hand-over is a boundary a cloned MLP cannot hit: it hovers over the target a few mm off,
# never lowering (traced in docs/learning.md, "A teacher, and six students"). On the 60
# seeded episodes this preset places as the default does (100 %, 2.4 mm).
#   ebvs-record --policy ebvs:place_teacher --env ebvs_gym/EBVSPickAndPlace-v1 ...
carry_tolerance_m: 0.01
