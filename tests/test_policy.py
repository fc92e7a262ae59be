"""The scripted controller's phase machine on scripted feature sequences."""

import dataclasses

import numpy as np
import pytest
from ebvs_gym.policies import EBVSPolicy, EBVSPolicyConfig, Phase, ServoGeometry
from gymnasium import spaces

from ebvs_gym.envs.estimate import GoalEstimate, goal_block
from ebvs_gym.envs.features import GOAL, FeatureLayout
from ebvs_gym.perception.polygon import circumcentre

LAYOUT = FeatureLayout(8)
GEOMETRY = ServoGeometry(
    focal_px=243.0,
    center_px=np.array([120.0, 90.0]),
    sensor_size=(240, 180),
    cups_offset_m=np.array([0.06, 0.0, 0.1]),
    cup_axis_image_angle=0.0,
    workspace_low=np.array([0.3, -0.6]),
    workspace_high=np.array([1.3, 0.6]),
    explore_region=(np.array([0.35, -0.55]), np.array([1.25, 0.55])),
    working_height_m=0.4,
    nominal_object_height_m=0.05,
    free_axes=("vx", "vy", "vz", "wz"),
    action_scales=np.array([0.15, 0.15, 0.1, 0.6]),
)
C_TH = 3


def features(**values) -> np.ndarray:
    """A features vector: defaults describe a camera at working height seeing nothing."""
    vec = np.zeros(LAYOUT.size, dtype=np.float32)
    defaults = {"corner_age": 1.0, "contiguity": -1.0, "camera_yaw_cos": 1.0, "suction": 0.0}
    for name, value in {**defaults, **values}.items():
        if name == "corners":
            pts = np.asarray(value, dtype=np.float64)
            norm = (pts - GEOMETRY.center_px) / np.array([120.0, 90.0])
            sl = LAYOUT.corners_slice()
            vec[sl.start : sl.start + 2 * len(pts)] = norm.ravel()
            ms = LAYOUT.mask_slice()
            vec[ms.start : ms.start + len(pts)] = 1.0
        else:
            vec[LAYOUT.index(name)] = value
    return vec


def seen(centroid_px, contiguity, desired_px=(120 + 243 * 0.06 / 0.35, 90.0), **more) -> np.ndarray:
    norm = (np.asarray(centroid_px) - GEOMETRY.center_px) / np.array([120.0, 90.0])
    dnorm = (np.asarray(desired_px) - GEOMETRY.center_px) / np.array([120.0, 90.0])
    return features(
        centroid_x=norm[0], centroid_y=norm[1], centroid_valid=1.0, corner_age=-1.0,
        contiguity=min(contiguity / C_TH, 2.0) - 1.0, desired_x=dnorm[0], desired_y=dnorm[1],
        **more,
    )  # fmt: skip


def make_policy(config: EBVSPolicyConfig | None = None) -> EBVSPolicy:
    """The controller on v0's features and 5-D actions, with ``config``."""
    space = spaces.Box(-np.inf, np.inf, (LAYOUT.size,), np.float32)
    action_space = spaces.Box(-1, 1, (5,), np.float32)
    return EBVSPolicy(space, action_space, config or EBVSPolicyConfig(), GEOMETRY, LAYOUT)


V1_LAYOUT = FeatureLayout(8, goal=True)


def make_v1_policy(config: EBVSPolicyConfig) -> EBVSPolicy:
    """The controller on v1's features (the goal, motion and search blocks after v0's)."""
    space = spaces.Box(-1, 1, (V1_LAYOUT.size,), np.float32)
    return EBVSPolicy(space, spaces.Box(-1, 1, (5,), np.float32), config, GEOMETRY, V1_LAYOUT)


def v1(vec: np.ndarray, goal_offset_mm: tuple[float, float] | None = None) -> np.ndarray:
    """v0's features ``vec`` in a v1 vector, its other blocks zero but, with
    ``goal_offset_mm``, the goal block: an estimate seen now, that far from the cups."""
    out = np.zeros(V1_LAYOUT.size, np.float32)
    out[: LAYOUT.size] = vec
    if goal_offset_mm is not None:
        goal = GoalEstimate(True, True, 0.0, np.asarray(goal_offset_mm) / 1000.0, 0.0)
        start = V1_LAYOUT.index("goal_known")
        out[start : start + len(GOAL)] = goal_block(goal)
    return out


@pytest.fixture
def policy():
    return make_policy()


def act(policy, vec):
    action, _ = policy.predict(vec[None], episode_start=None)
    return action[0]


def test_explores_until_contiguity_reaches_threshold(policy):
    act(policy, features())
    assert policy.phase() == Phase.EXPLORE
    target = policy.explore_target()
    low, high = GEOMETRY.explore_region
    assert np.all(target >= low) and np.all(target <= high)
    fast = act(policy, features())
    assert np.linalg.norm(fast[:2] * 0.15) == pytest.approx(0.15, rel=1e-3)
    stray = act(policy, features(corner_age=-1.0))  # a fresh corner event, no heat-map peak
    assert np.linalg.norm(stray[:2] * 0.15) == pytest.approx(0.15, rel=1e-3)
    slow = act(policy, seen((60, 50), contiguity=2))  # corner evidence: slow down, keep exploring
    assert policy.phase() == Phase.EXPLORE
    assert np.linalg.norm(slow[:2] * 0.15) == pytest.approx(0.04, rel=1e-3)
    act(policy, seen((60, 50), contiguity=3))
    assert policy.phase() == Phase.REACH


def test_the_policys_contiguity_threshold_decides_against_the_envs_count():
    """The features carry the count over the env's C_th (3); a policy asking for 5 waits
    at a count of 4, where the env's own threshold would start the reach."""
    phases = {}
    for threshold in (3, 5):
        strict = make_policy(EBVSPolicyConfig(contiguity_threshold=threshold))
        act(strict, seen((60, 50), contiguity=4))
        phases[threshold] = strict.phase()
        act(strict, seen((60, 50), contiguity=5))
        assert strict.phase() == Phase.REACH
    assert phases == {3: Phase.REACH, 5: Phase.EXPLORE}
    assert LAYOUT.contiguity_count(LAYOUT.encode_contiguity(4)) == pytest.approx(4)


def test_reach_servos_toward_centroid_and_falls_back_when_lost(policy):
    act(policy, seen((200, 150), contiguity=3))
    assert policy.phase() == Phase.REACH
    action = act(policy, seen((200, 150), contiguity=3))
    # The object is right of and below the desired point: move the camera right (+x) and down (+y).
    assert action[0] > 0 and action[1] > 0 and action[2] == 0 and action[3] == 0
    assert action[4] < 0  # suction off
    for _ in range(int(0.4 / 0.02) + 1):
        act(policy, features())  # centroid lost
    assert policy.phase() == Phase.EXPLORE


DESIRED = (120 + 243 * 0.06 / 0.35, 90.0)
TRIANGLE = [
    (DESIRED[0] + 30 * np.cos(a), DESIRED[1] + 30 * np.sin(a)) for a in (0.3, 0.3 + 2.1, 0.3 + 4.2)
]


def first_align_action(policy) -> np.ndarray:
    """Centre a triangle on p_cc for the steps it takes to align; the first turn's action."""
    for _ in range(1 + 5):
        act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE))
    assert policy.phase() == Phase.ALIGN
    return act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE))


def test_centred_then_align_then_descend(policy):
    desired, corners = DESIRED, TRIANGLE
    action = first_align_action(policy)
    # Farthest corners at 0.3 rad (mod 2π/3 and π): turn the camera by +0.3 rad about z, and
    # translate to keep the cups' centre (0.06, 0, 0.1) still: v = -ω × r = (0, -ω·0.06, 0).
    wz = action[3] * 0.6
    assert wz == pytest.approx(0.4, rel=1e-3)
    assert action[1] * 0.15 == pytest.approx(-wz * 0.06, rel=1e-3)
    # The yaw reaches its goal (world yaw falls as the camera turns about its downward z).
    yaw = -0.3
    act(
        policy,
        seen(
            desired,
            contiguity=4,
            corners=corners,
            camera_yaw_sin=np.sin(yaw),
            camera_yaw_cos=np.cos(yaw),
        ),
    )
    assert policy.phase() == Phase.REACH
    turned = {"camera_yaw_sin": np.sin(yaw), "camera_yaw_cos": np.cos(yaw)}
    for _ in range(4):  # five centred steps again, counted from the align's end
        act(policy, seen(desired, contiguity=4, corners=corners, **turned))
    assert policy.phase() == Phase.REACH
    act(policy, seen(desired, contiguity=4, corners=corners, **turned))
    assert policy.phase() == Phase.DESCEND


def test_a_partial_view_is_centred_before_servoing_to_the_desired_point(policy):
    """One corner in view: its mean is no centroid, so bring it to the image centre first."""
    desired = (120 + 243 * 0.06 / 0.35, 90.0)
    one_corner = {"corners": [(150.0, 130.0)]}
    act(policy, seen((150.0, 130.0), contiguity=3, desired_px=desired, **one_corner))
    action = act(policy, seen((150.0, 130.0), contiguity=3, desired_px=desired, **one_corner))
    # Toward the image centre (119.5, 89.5): the camera moves right (+x) and down (+y) the
    # same way the error points, with the ratio of the error to the centre, not to p_cc.
    assert action[1] / action[0] == pytest.approx((130 - 89.5) / (150 - 119.5), rel=1e-2)
    centre = (119.5, 89.5)
    steps = round(EBVSPolicyConfig().partial_view_patience_s / 0.02)
    for _ in range(steps // 2):  # still waiting, centred: it holds still
        action = act(policy, seen(centre, contiguity=3, desired_px=desired, corners=[centre]))
    assert np.abs(action[:2]).max() < 0.05
    for _ in range(steps // 2 + 1):  # patience runs out
        action = act(policy, seen(centre, contiguity=3, desired_px=desired, corners=[centre]))
    assert action[0] < 0  # now toward p_cc, right of the centre: the camera moves left
    assert policy.phase() == Phase.REACH


def test_descend_contact_suction_lift(policy):
    policy.predict(features()[None])
    policy._states[0].phase = Phase.DESCEND
    down = act(policy, features(centroid_valid=0.0))  # track loss ignored while descending
    assert policy.phase() == Phase.DESCEND and down[2] > 0 and down[4] < 0
    touch = act(policy, features(cup1_contact=1.0))
    assert touch[4] > 0 and 0 < touch[2] < down[2]
    lift = act(policy, features(cup1_contact=1.0, cup2_contact=1.0, attached=1.0, suction=1.0))
    assert policy.phase() == Phase.LIFT and lift[2] < 0 and lift[4] > 0


def cups_at(height_m: float, **more) -> np.ndarray:
    """v0's features with the cups ``height_m`` over the table (working height 0.4 m)."""
    return features(gripper_z=height_m / 0.4 - 1.0, **more)


@pytest.mark.parametrize(
    ("height_m", "contacts", "speed"),
    [
        (0.30, {}, 0.10),  # fast, far above the nominal top (5 cm) plus the approach (4 cm)
        (0.085, {}, 0.03),  # within 4 cm of the nominal top: the approach speed
        (0.06, {"cup1_contact": 1.0}, 0.01),  # a cup touches: the contact speed, suction on
        (0.06, {"cup2_contact": 1.0}, 0.01),  # the other cup alone, the same
    ],
)
def test_the_descents_speed_in_each_zone(height_m, contacts, speed):
    """Straight down along the optical axis (v0: no goal block), nothing else commanded."""
    policy = make_policy()
    policy.predict(features()[None])
    policy._states[0].phase = Phase.DESCEND
    action = act(policy, cups_at(height_m, **contacts))
    suction = 1.0 if contacts else -1.0
    np.testing.assert_allclose(action, [0.0, 0.0, speed / 0.1, 0.0, suction], atol=1e-6)


def test_the_lift_rises_straight_up_holding():
    policy = make_policy()
    policy.predict(features()[None])
    policy._states[0].phase = Phase.DESCEND
    held = {"cup1_contact": 1.0, "cup2_contact": 1.0, "attached": 1.0, "suction": 1.0}
    for _ in range(2):  # the step that sees the attach, and the next
        action = act(policy, cups_at(0.06, **held))
        assert policy.phase() == Phase.LIFT
        np.testing.assert_allclose(action, [0.0, 0.0, -0.08 / 0.1, 0.0, 1.0], atol=1e-6)


def test_the_carry_starts_carry_height_over_where_the_cups_attached():
    """Pick and place: the cups attach at 6 cm; the lift's next step sees them 8 mm higher,
    but the carry height (10 cm) counts from the attach: carrying from 16 cm, not 16.8."""
    layout = FeatureLayout(8, goal=True, place_target=True)
    space = spaces.Box(-1, 1, (layout.size,), np.float32)
    policy = EBVSPolicy(space, spaces.Box(-1, 1, (5,), np.float32), None, GEOMETRY, layout)

    def place(height_m, **more):
        vec = np.zeros(layout.size, np.float32)
        vec[: LAYOUT.size] = cups_at(height_m, **more)
        vec[layout.index("target_dx")] = 0.2  # the target 0.3 m along x: the carry goes on
        vec[layout.index("target_dx_fine")] = 1.0
        return vec

    held = {"cup1_contact": 1.0, "cup2_contact": 1.0, "attached": 1.0, "suction": 1.0}
    policy.predict(place(0.3)[None])
    policy._states[0].phase = Phase.DESCEND
    act(policy, place(0.06, **held))
    act(policy, place(0.068, **held))
    assert policy.phase() == Phase.LIFT
    act(policy, place(0.161, **held))
    assert policy.phase() == Phase.CARRY


def test_a_measured_correction_moves_the_v1_descents_goal():
    """With p_cc's correction (2, -1) mm the descent centres the cups on the estimate less the
    correction: the estimate (4, 2) mm off, the cups go (2, 3) mm, at 3/s."""
    policy = make_v1_policy(EBVSPolicyConfig(pcc_correction_m=(0.002, -0.001)))
    vec = v1(cups_at(0.2), (4.0, 2.0))
    policy.predict(vec[None])
    policy._states[0].phase = Phase.DESCEND
    action = act(policy, vec)
    np.testing.assert_allclose(action[:2], [0.006 / 0.15, 0.009 / 0.15], rtol=1e-6)


def reaching(config: EBVSPolicyConfig) -> EBVSPolicy:
    """A v0 controller in its reach: the step that starts it taken, the whole object seen
    away from p_cc (neither a partial view's wait nor a centred step counted)."""
    policy = make_policy(config)
    away = [(x - 100.0, y - 30.0) for x, y in TRIANGLE]
    act(policy, seen((DESIRED[0] - 100.0, 60.0), contiguity=4, corners=away))
    assert policy.phase() == Phase.REACH
    return policy


@pytest.mark.parametrize("grasp_centre", ["mean", "circumcentre"])
def test_the_pixel_origin_is_the_configs_for_every_point(grasp_centre):
    """With the env's principal point half a pixel off the sensor's centre (119.5, 89.5), read
    about it ("principal_point", the default), the centre (the centroid's entries or the
    corners' circle) and p_cc all move by the same half pixel: centred, no motion."""
    geometry = dataclasses.replace(GEOMETRY, center_px=np.array([119.5, 89.5]))
    space = spaces.Box(-np.inf, np.inf, (LAYOUT.size,), np.float32)
    config = EBVSPolicyConfig(grasp_centre=grasp_centre)
    policy = EBVSPolicy(space, spaces.Box(-1, 1, (5,), np.float32), config, geometry, LAYOUT)
    away = [(x - 100.0, y - 30.0) for x, y in TRIANGLE]
    act(policy, seen((DESIRED[0] - 100.0, 60.0), contiguity=4, corners=away))
    action = act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE))
    np.testing.assert_allclose(action[:4], 0.0, atol=1e-6)


# A kite (no circle within 3 px through its corners): its corners' mean and its area
# centroid (shoelace, worked out for these corners) lie 8.1 px apart.
KITE = np.array([(0.0, 0.0), (20.0, -15.0), (60.0, 0.0), (20.0, 15.0)])
KITE_MEAN = KITE.mean(axis=0)  # (25, 0)
KITE_CENTROID = np.array([(0.0 + 20.0 + 60.0) / 3, 0.0])  # both halves' triangles: (26.67, 0)


def kite_seen(at: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """The kite with ``at`` (its mean or its centroid) on the pixel ``centre``."""
    corners = KITE - at + centre
    return seen(corners.mean(axis=0), contiguity=4, corners=[tuple(c) for c in corners])


@pytest.mark.parametrize(
    ("unfitted", "patience_s", "held", "target"),
    [
        ("mean", 0.0, KITE_MEAN, DESIRED),  # waited: its mean servoed onto p_cc
        ("polygon", 0.0, KITE_CENTROID, DESIRED),  # waited: its area centroid onto p_cc
        ("polygon", 2.0, KITE_MEAN, (120.0, 90.0)),  # waiting: its mean to the image centre
    ],
)
def test_an_unfitted_kite_is_servoed_on_its_mean_or_its_area_centroid(
    unfitted, patience_s, held, target
):
    config = EBVSPolicyConfig(unfitted_centre=unfitted, partial_view_patience_s=patience_s)
    policy = reaching(config)
    action = act(policy, kite_seen(held, np.array(target)))
    np.testing.assert_allclose(action[:4], 0.0, atol=1e-6)  # what it servoes is there
    other = KITE_CENTROID if held is KITE_MEAN else KITE_MEAN
    moved = act(policy, kite_seen(other, np.array(target)))
    assert abs(moved[0]) > 0.01  # 1.6 px off it: a motion


def test_collinear_corners_have_no_area_centroid_and_keep_their_mean():
    """Four corners on a line fit no circle, and span no polygon: "polygon" keeps their mean."""
    config = EBVSPolicyConfig(unfitted_centre="polygon", partial_view_patience_s=0.0)
    policy = reaching(config)
    line = [(DESIRED[0] + dx, DESIRED[1]) for dx in (-30.0, -10.0, 5.0, 35.0)]
    action = act(policy, seen(DESIRED, contiguity=4, corners=line))
    np.testing.assert_allclose(action[:4], 0.0, atol=1e-6)


def test_a_partial_view_waits_partial_view_patience_s_at_the_image_centre():
    """Two corners, the object at the image centre: while waiting (0.04 s, two decisions of
    0.02 s) the reach holds it there; then it servoes it onto p_cc, right of the centre."""
    policy = reaching(EBVSPolicyConfig(partial_view_patience_s=0.04))
    centre = (120.0, 90.0)
    two = [(100.0, 90.0), (140.0, 90.0)]
    actions = [act(policy, seen(centre, contiguity=4, corners=two)) for _ in range(3)]
    np.testing.assert_allclose(np.array(actions)[:2, :4], 0.0, atol=1e-6)
    assert actions[2][0] < -0.1  # p_cc is right of the object: the camera moves left


def test_a_centroid_on_p_cc_while_waiting_for_the_whole_object_is_not_centred():
    policy = reaching(EBVSPolicyConfig())
    two = [(DESIRED[0] - 20, 90.0), (DESIRED[0] + 20, 90.0)]
    for _ in range(10):
        act(policy, seen(DESIRED, contiguity=4, corners=two))
    assert policy.phase() == Phase.REACH


def test_centred_steps_must_follow_each_other():
    """Four centred steps, one off by 2 px, four more: not yet (five in a row); one more: align."""
    policy = reaching(EBVSPolicyConfig())
    off = [(x + 2.0, y) for x, y in TRIANGLE]
    for corners in [TRIANGLE] * 4 + [off] + [TRIANGLE] * 4:
        act(policy, seen(DESIRED, contiguity=4, corners=corners))
    assert policy.phase() == Phase.REACH
    act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE))
    assert policy.phase() == Phase.ALIGN


def test_a_stored_correction_moves_the_reachs_set_point():
    """p_cc + (3, -2) mm at the object: f x correction / Z pixels right of and above p_cc."""
    policy = reaching(EBVSPolicyConfig(pcc_correction_m=(0.003, -0.002)))
    depth = 0.4 + 0.1 - 0.05  # the cups at the working height, the camera 10 cm above them
    shift = np.array([0.003, -0.002]) * 243.0 / depth
    at = [(x + shift[0], y + shift[1]) for x, y in TRIANGLE]
    action = act(policy, seen(DESIRED, contiguity=4, corners=at))
    np.testing.assert_allclose(action[:4], 0.0, atol=1e-6)


@pytest.mark.parametrize("turn_deg", [90.0, 0.5])
def test_calibration_turns_centres_again_and_measures_the_correction(turn_deg):
    """Centred on p_cc, CALIBRATE turns the camera counter-clockwise (world yaw up) by the
    turn, stops there, and the reach centres again; the cups 1 cm further along the world's x
    after a quarter turn measure the correction (I - R)^-1 t = (-5, 5) mm (worked by hand: t
    is (0, 10) mm in the turned camera's axes), which the reach then servoes: five centred
    steps later it aligns."""
    policy = reaching(EBVSPolicyConfig(calibrate_turn_deg=turn_deg))
    for _ in range(5):
        act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE))
    assert policy.phase() == Phase.CALIBRATE
    if turn_deg < 1.0:  # within the align's tolerance of 1 degree: no turn to make
        return
    turning = act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE))
    assert turning[3] < 0  # the camera's z points down: world yaw up is wz < 0
    quarter = {"camera_yaw_sin": 1.0, "camera_yaw_cos": 0.0, "gripper_x": 0.02}  # +1 cm
    act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE, **quarter))
    assert policy.phase() == Phase.REACH
    for _ in range(4):  # centred again for five steps, counted from the turn's end
        act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE, **quarter))
    assert policy.pcc_correction_m() is None
    act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE, **quarter))
    np.testing.assert_allclose(policy.pcc_correction_m(), [-0.005, 0.005], atol=1e-12)
    assert policy.phase() == Phase.REACH
    # The set point moved by f x correction / Z: held there, no motion, and five centred
    # steps from the measurement on, it aligns.
    depth = 0.4 + 0.1 - 0.05
    shift = np.array([-0.005, 0.005]) * 243.0 / depth
    at = [(x + shift[0], y + shift[1]) for x, y in TRIANGLE]
    for _ in range(4):
        action = act(policy, seen(DESIRED, contiguity=4, corners=at, **quarter))
        np.testing.assert_allclose(action[:4], 0.0, atol=1e-6)
        assert policy.phase() == Phase.REACH
    act(policy, seen(DESIRED, contiguity=4, corners=at, **quarter))
    assert policy.phase() == Phase.ALIGN


def yawed(deg: float, **more) -> dict:
    """Feature entries of a camera heading ``deg`` (world yaw, degrees)."""
    rad = np.radians(deg)
    return {"camera_yaw_sin": np.sin(rad), "camera_yaw_cos": np.cos(rad), **more}


def calibrating(turn_deg: float, yaw_deg: float = 0.0) -> EBVSPolicy:
    """A v0 controller centred on p_cc at ``yaw_deg``, its calibration turn begun."""
    policy = reaching(EBVSPolicyConfig(calibrate_turn_deg=turn_deg))
    for _ in range(5):
        act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE, **yawed(yaw_deg)))
    assert policy.phase() == Phase.CALIBRATE
    return policy


def test_the_calibration_turn_ends_where_it_stalls():
    """Turning at 0.46 degrees a step it goes on; held still (the wrist at its limit) for
    0.3 s, 15 decisions of 0.02 s, it ends and the reach centres again."""
    policy = calibrating(90.0)
    for k in range(1, 21):
        act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE, **yawed(0.46 * k)))
    assert policy.phase() == Phase.CALIBRATE
    phases = []
    for _ in range(17):
        act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE, **yawed(0.46 * 20)))
        phases.append(policy.phase())
    assert phases[:14] == [Phase.CALIBRATE] * 14 and phases[-1] == Phase.REACH


def test_a_half_turn_calibration_goes_counter_clockwise():
    policy = calibrating(180.0)
    action = act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE))
    assert action[3] < 0  # world yaw up, not the other way round (as short)


def test_a_calibration_across_180_degrees_ends_at_its_goal_and_measures_the_quarter_turn():
    """From 170 degrees a quarter turn to 260 (-100): on at 200 (-160), done at -100; the cups
    1 cm along the world's x measure the correction (I - R)^-1 t, t that cm in the turned
    camera's axes (x at 260 degrees, y at 170), worked out by hand for R a quarter turn."""
    policy = calibrating(90.0, yaw_deg=170.0)
    on = act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE, **yawed(-160.0)))
    assert policy.phase() == Phase.CALIBRATE and on[3] < 0
    there = yawed(-100.0, gripper_x=0.02)
    act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE, **there))
    assert policy.phase() == Phase.REACH
    for _ in range(5):
        act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE, **there))
    a = np.radians(-100.0)
    t = 0.01 * np.array([np.cos(a), np.sin(a)])  # (1 cm, 0) on the camera's x and y axes
    want = [(t[0] - t[1]) / 2, (t[0] + t[1]) / 2]  # (I - R)^-1 = [[1, -1], [1, 1]] / 2
    np.testing.assert_allclose(policy.pcc_correction_m(), want, atol=1e-9)


@pytest.mark.parametrize(
    ("turn_deg", "start_deg", "measured"),
    [(5.0, 0.0, False), (10.5, 0.0, True), (5.0, 178.0, False)],
)
def test_a_turn_under_10_degrees_measures_no_correction(turn_deg, start_deg, measured):
    """Five degrees tell no correction, from 178 degrees (ending at -177) too; 10.5 do."""
    policy = calibrating(turn_deg, yaw_deg=start_deg)
    done = yawed(start_deg + turn_deg, gripper_x=0.002)  # the cups 1 mm along x
    act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE, **done))
    assert policy.phase() == Phase.REACH
    for _ in range(5):
        act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE, **done))
    correction = policy.pcc_correction_m()
    assert correction.shape == (2,) and (np.abs(correction).max() > 1e-3) == measured
    if not measured:
        np.testing.assert_array_equal(correction, [0.0, 0.0])


@pytest.mark.parametrize("start_deg", [0.0, -175.0])
def test_the_align_turns_the_short_way_across_180_degrees(start_deg):
    """Far corners at 0.5 rad (28.6 degrees): the camera turns by +0.5 about its z (world yaw
    down, wz > 0), and keeps turning that way where the yaw passes -180 degrees."""
    corners = [(DESIRED[0] + 30 * np.cos(a), DESIRED[1] + 30 * np.sin(a)) for a in (0.5, 2.6, 4.7)]
    policy = reaching(EBVSPolicyConfig())
    for _ in range(6):
        act(policy, seen(DESIRED, contiguity=4, corners=corners, **yawed(start_deg)))
    assert policy.phase() == Phase.ALIGN
    for yaw in (start_deg, start_deg - 10.0):  # -185: read as +175
        action = act(policy, seen(DESIRED, contiguity=4, corners=corners, **yawed(yaw)))
        assert policy.phase() == Phase.ALIGN and action[3] == pytest.approx(0.4 / 0.6)


def test_the_aligns_goal_reads_the_corners_about_the_configs_origin():
    """The env's principal point half a pixel off the sensor's centre, a tolerance of 0.1
    degree: the far corner at 0.3 rad about the corners' own circle, so the align is done at
    a world yaw of -0.3 rad exactly (corners read about another origin than their centre
    would put it 0.6 degree off)."""
    geometry = dataclasses.replace(GEOMETRY, center_px=np.array([119.5, 89.5]))
    space = spaces.Box(-np.inf, np.inf, (LAYOUT.size,), np.float32)
    config = EBVSPolicyConfig(align_tolerance_deg=0.1)
    policy = EBVSPolicy(space, spaces.Box(-1, 1, (5,), np.float32), config, geometry, LAYOUT)
    away = [(x - 100.0, y - 30.0) for x, y in TRIANGLE]
    act(policy, seen((DESIRED[0] - 100.0, 60.0), contiguity=4, corners=away))
    for _ in range(5):
        act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE))
    assert policy.phase() == Phase.ALIGN
    act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE))
    act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE, **yawed(np.degrees(-0.3))))
    assert policy.phase() == Phase.REACH


def test_before_any_observation_it_explores_with_no_correction():
    policy = make_policy(EBVSPolicyConfig(pcc_correction_m=(0.001, 0.0)))
    assert policy.phase() == Phase.EXPLORE and policy.pcc_correction_m() is None
    act(policy, features())
    np.testing.assert_array_equal(policy.pcc_correction_m(), [0.001, 0.0])


def test_the_v1_explore_heads_along_the_search_block_at_full_speed():
    """v1's search block gives the sweep's heading (camera frame): followed at the explore
    speed whatever its length (here 0.5)."""
    policy = make_v1_policy(EBVSPolicyConfig())
    vec = v1(features())
    vec[V1_LAYOUT.index("search_dx")], vec[V1_LAYOUT.index("search_dy")] = 0.3, -0.4
    action = act(policy, vec)
    assert policy.phase() == Phase.EXPLORE
    np.testing.assert_allclose(action, [0.6, -0.8, 0.0, 0.0, -1.0], atol=1e-6)


def test_the_v0_sweep_heads_for_its_next_waypoint_and_takes_the_one_after_on_arrival():
    policy = make_policy()
    act(policy, features())
    first = policy.explore_target()
    position = GEOMETRY.camera_xy(LAYOUT.unpack(features()))
    heading = (first - position) / np.linalg.norm(first - position)
    action = act(policy, features())
    # The camera looks down at yaw 0: its x is the world's x, its y the world's -y.
    np.testing.assert_allclose(action[:2], [heading[0], -heading[1]], atol=1e-6)
    # The view's centre within 3 cm of the waypoint: the next one is the target.
    cups = GEOMETRY.gripper_xy(LAYOUT.unpack(features())) + (first - position)
    entries = (cups - [0.8, 0.0]) / [0.5, 0.6]  # the workspace's centre and half size
    act(policy, features(gripper_x=entries[0], gripper_y=entries[1]))
    second = policy.explore_target()
    assert np.linalg.norm(second - first) > 0.03


def test_a_config_comes_from_a_shipped_name_or_a_file(tmp_path):
    shipped = EBVSPolicyConfig.from_yaml("look_then_move")
    assert shipped.servo_point == "image_centre" and shipped.centred_steps == 2
    path = tmp_path / "mine.yaml"
    path.write_text("gain_per_s: 4.5\n")
    assert EBVSPolicyConfig.from_yaml(path).gain_per_s == 4.5
    assert EBVSPolicyConfig.from_yaml(str(path)).gain_per_s == 4.5


def test_the_reach_starts_with_no_time_lost():
    """Found, then unseen for one step: 0.02 s lost of the 0.4 s allowed, still reaching."""
    policy = reaching(EBVSPolicyConfig())
    act(policy, features())
    assert policy.phase() == Phase.REACH


def test_an_object_lost_after_the_align_is_aligned_again():
    """Aligned, then lost for longer than lost_after_s: explored again, found, centred: it
    aligns again before it descends (the alignment belonged to the object it lost)."""
    policy = make_policy()
    first_align_action(policy)
    policy._states[0].aligned = True  # as the align's end leaves it
    policy._states[0].phase = Phase.REACH
    for _ in range(int(0.4 / 0.02) + 1):
        act(policy, features())
    assert policy.phase() == Phase.EXPLORE
    for _ in range(1 + 5):
        act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE))
    assert policy.phase() == Phase.ALIGN


def test_the_carry_holds_and_places_when_over_the_target():
    """Pick and place: the lift holds the object (suction on); at the carry height, with the
    target 0.3 m away along x, it carries at full planar speed holding; over the target it
    places at once."""
    layout = FeatureLayout(8, goal=True, place_target=True)
    space = spaces.Box(-1, 1, (layout.size,), np.float32)

    def place(height_m, target_x_m):
        vec = np.zeros(layout.size, np.float32)
        held = {"cup1_contact": 1.0, "cup2_contact": 1.0, "attached": 1.0, "suction": 1.0}
        vec[: LAYOUT.size] = cups_at(height_m, **held)
        vec[layout.index("target_dx")] = target_x_m / 1.5
        vec[layout.index("target_dx_fine")] = np.tanh(target_x_m / 0.01)
        return vec

    for target_x_m, phase in ((0.3, Phase.CARRY), (0.0, Phase.PLACE)):
        policy = EBVSPolicy(space, spaces.Box(-1, 1, (5,), np.float32), None, GEOMETRY, layout)
        policy.predict(place(0.3, target_x_m)[None])
        policy._states[0].phase = Phase.DESCEND
        act(policy, place(0.06, target_x_m))
        lift = act(policy, place(0.1, target_x_m))
        assert policy.phase() == Phase.LIFT and lift[4] == 1.0
        carry = act(policy, place(0.17, target_x_m))
        assert policy.phase() == phase and carry[4] == 1.0
        if phase == Phase.CARRY:
            np.testing.assert_allclose(carry[:4], [1.0, 0.0, 0.0, 0.0], atol=1e-6)
            again = act(policy, place(0.17, target_x_m))  # a step in the carry itself
            np.testing.assert_array_equal(again, carry)
            act(policy, place(0.17, 0.0))  # arrived: placing from the same step
            assert policy.phase() == Phase.PLACE
            continue
        # Placing: down at the descent's speed while the object's bottom (the cups less their
        # attach height) is 11 cm up; at the attach height it touches: let go and rise, back
        # to the carry height, then hold.
        np.testing.assert_allclose(carry[:4], [0.0, 0.0, 1.0, 0.0], atol=1e-6)
        lowering = act(policy, place(0.12, 0.0))
        assert policy.phase() == Phase.PLACE
        np.testing.assert_allclose(lowering, [0.0, 0.0, 1.0, 0.0, 1.0], atol=1e-6)
        released = act(policy, place(0.06, 0.0))
        assert policy.phase() == Phase.RELEASE
        np.testing.assert_allclose(released, [0.0, 0.0, -0.8, 0.0, -1.0], atol=1e-6)
        rising = act(policy, place(0.12, 0.0))  # under the attach height plus 10 cm: on up
        np.testing.assert_allclose(rising, [0.0, 0.0, -0.8, 0.0, -1.0], atol=1e-6)
        risen = act(policy, place(0.17, 0.0))
        np.testing.assert_allclose(risen, [0.0, 0.0, 0.0, 0.0, -1.0], atol=1e-6)


def test_batched_predict_keeps_state_per_env_and_resets_on_episode_start(policy):
    batch = np.stack([features(), seen((60, 50), contiguity=3)])
    actions, state = policy.predict(batch, episode_start=np.array([True, True]))
    assert actions.shape == (2, 5) and state is None
    assert [policy.phase(0), policy.phase(1)] == [Phase.EXPLORE, Phase.REACH]
    policy.predict(batch, episode_start=np.array([False, True]))
    assert [policy.phase(0), policy.phase(1)] == [Phase.EXPLORE, Phase.REACH]
    policy.predict(np.stack([features(), features()]), episode_start=np.array([False, True]))
    assert policy.phase(1) == Phase.EXPLORE


def test_rejects_observations_without_features():
    with pytest.raises(ValueError, match="features"):
        EBVSPolicy(
            spaces.Box(0, 255, (3, 36, 36), np.uint8), spaces.Box(-1, 1, (5,)), geometry=GEOMETRY
        )


def test_circumcentre_of_part_of_a_regular_polygon_is_its_centre():
    centre = np.array([100.0, 80.0])
    pentagon = centre + 40 * np.stack([np.cos(a := 0.3 + np.arange(5) * 2 * np.pi / 5),
                                      np.sin(a)], axis=1)  # fmt: skip
    three = pentagon[:3] + np.random.default_rng(0).normal(0, 0.5, (3, 2))
    assert np.linalg.norm(circumcentre(three, 3.0) - centre) < 2.0
    assert np.linalg.norm(three.mean(axis=0) - centre) > 10  # where the mean would be
    assert circumcentre(pentagon[:2], 3.0) is None  # two corners: no circle
    assert circumcentre(np.array([[0, 0], [10, 0.1], [20, 0]]), 3.0) is None  # nearly collinear
    outlier = np.vstack([pentagon[:4], centre + np.array([5.0, 0.0])])
    assert circumcentre(outlier, 3.0) is None  # a false corner inside: the fit is poor


def test_reach_servos_the_circumcentre_of_the_corners_onto_the_desired_point(policy):
    """Three corners of a pentagon centred on p_cc: the mean is off, the policy stays put."""
    desired = (120 + 243 * 0.06 / 0.35, 90.0)
    angles = (0.0, 1.26, 2.51)  # three corners of a regular pentagon
    corners = [(desired[0] + 30 * np.cos(a), desired[1] + 30 * np.sin(a)) for a in angles]
    mean = tuple(np.mean(corners, axis=0))
    for _ in range(5):
        act(policy, seen(mean, contiguity=4, corners=corners))
    assert policy.phase() == Phase.ALIGN  # centred on the circumcentre for five steps


def test_corners_no_circle_passes_through_are_centred_before_servoing(policy):
    """Three nearly collinear corners (one false, on an edge): not the whole object yet."""
    desired = (120 + 243 * 0.06 / 0.35, 90.0)
    corners = [(100.0, 90.0), (120.0, 90.6), (140.0, 90.0)]
    mean = tuple(np.mean(corners, axis=0))
    act(policy, seen(mean, contiguity=3, desired_px=desired, corners=corners))
    action = act(policy, seen(mean, contiguity=3, desired_px=desired, corners=corners))
    # Toward the image centre, a pixel away, not toward p_cc, 40 px to the right.
    assert abs(action[0]) < 0.1 and policy.phase() == Phase.REACH
    policy.reset()
    fitted = [(120 + 30 * np.cos(a), 90 + 30 * np.sin(a)) for a in (0.3, 2.4, 4.5)]
    act(policy, seen((120.0, 90.0), contiguity=3, desired_px=desired, corners=fitted))
    action = act(policy, seen((120.0, 90.0), contiguity=3, desired_px=desired, corners=fitted))
    assert action[0] < -0.5  # a circle fits: toward p_cc


def test_align_about_the_cups_needs_no_translation():
    space = spaces.Box(-np.inf, np.inf, (LAYOUT.size,), np.float32)
    cups = EBVSPolicy(
        space,
        spaces.Box(-1, 1, (5,), np.float32),
        EBVSPolicyConfig(),
        dataclasses.replace(GEOMETRY, reference="cups"),
    )
    action = first_align_action(cups)
    assert action[3] * 0.6 == pytest.approx(0.4, rel=1e-3)
    np.testing.assert_allclose(action[:3], 0.0, atol=1e-9)  # about the camera: vy = -ω·0.06


def test_the_policy_reads_the_v0_part_of_v1_features():
    layout = FeatureLayout(8, goal=True)
    space = spaces.Box(-1, 1, (layout.size,), np.float32)
    policy = EBVSPolicy(space, spaces.Box(-1, 1, (5,), np.float32), layout=layout)
    assert policy.layout == layout
    with pytest.raises(ValueError, match="do not match the layout"):
        EBVSPolicy(space, spaces.Box(-1, 1, (5,), np.float32), layout=FeatureLayout(8))


@pytest.mark.parametrize(
    ("offset_mm", "gain", "centres"), [((4.0, -2.0), 3.0, True), ((4.0, -2.0), 0.0, False),
                                       ((12.0, 0.0), 3.0, False)],
)  # fmt: skip
def test_the_v1_descent_centres_on_a_near_goal_estimate_only(offset_mm, gain, centres):
    """With the goal block (v1) the descent follows the estimate within the gate (8 mm):
    beyond it the estimate is a close view's false corners; gain 0 is the paper's open loop."""
    policy = make_v1_policy(EBVSPolicyConfig(descend_centring_gain_per_s=gain))
    vec = v1(features(), offset_mm)
    policy.predict(vec[None])
    policy._states[0].phase = Phase.DESCEND
    action = act(policy, vec)
    assert action[2] > 0  # descending either way
    if centres:  # 3/s x (4, -2) mm = (12, -6) mm/s, in action units of 0.15 m/s
        np.testing.assert_allclose(action[:2], [0.012 / 0.15, -0.006 / 0.15], rtol=1e-3)
    else:
        np.testing.assert_allclose(action[:2], 0.0, atol=1e-9)


def test_a_dict_observation_is_read_by_its_features_entry():
    """obs_mode "dict": the features under "features" (the surfaces beside them unread) act
    as the vector does, to the bit; float32 or float64 features alike."""
    features_space = spaces.Box(-np.inf, np.inf, (LAYOUT.size,), np.float32)
    space = spaces.Dict({"features": features_space, "surfaces": spaces.Box(0, 255, (3, 4, 4))})
    actions = spaces.Box(-1, 1, (5,), np.float32)
    on_dict = EBVSPolicy(space, actions, None, GEOMETRY, LAYOUT)
    on_vector = EBVSPolicy(features_space, actions, None, GEOMETRY, LAYOUT)
    assert on_dict.observation_space is space and on_dict.action_space is actions
    vec = seen(
        (200.0, 150.0), contiguity=4, corners=[(190.0, 140.0), (210.0, 140.0), (200.0, 160.0)]
    )
    for _ in range(3):
        a, _ = on_dict.predict({"features": vec, "surfaces": np.zeros((3, 4, 4))})
        b, _ = on_vector.predict(vec.astype(np.float64))
        assert a.dtype == np.float32 and a.tobytes() == b.tobytes()


@pytest.mark.parametrize(
    ("space", "says"),
    [
        (
            spaces.Dict({"surfaces": spaces.Box(0, 255, (3, 4, 4))}),
            r"^EBVSPolicy needs the 'features' observation \(obs_mode 'features' or 'dict'\)$",
        ),
        (spaces.Box(0, 255, (LAYOUT.size,), np.uint8), r"needs obs_mode 'features' or 'dict'"),
        (
            spaces.Box(-1, 1, (LAYOUT.size + 1,), np.float32),
            r"^features of size 43 fit no v0 layout \(a v1 env's carry the goal, motion and "
            r"search blocks too\): for an env, use EBVSPolicy.from_env\(env\), which takes the "
            r"layout, the geometry and its config from the env$",
        ),
    ],
)
def test_an_observation_it_cannot_read_is_refused_by_name(space, says):
    with pytest.raises(ValueError, match=says):
        EBVSPolicy(space, spaces.Box(-1, 1, (5,), np.float32), None, GEOMETRY)


def test_an_action_space_of_other_axes_is_refused_by_name():
    space = spaces.Box(-np.inf, np.inf, (LAYOUT.size,), np.float32)
    says = (
        r"^action space \(7,\) does not match the free axes \('vx', 'vy', 'vz', 'wz'\) plus "
        r"suction$"
    )
    with pytest.raises(ValueError, match=says):
        EBVSPolicy(space, spaces.Box(-1, 1, (7,), np.float32), None, GEOMETRY, LAYOUT)


def test_the_sweep_passes_the_border_by_the_configs_margin():
    targets = []
    for past in (0.0, 0.1):
        policy = make_policy(EBVSPolicyConfig(sweep_past_border_m=past))
        act(policy, features())
        targets.append(policy.explore_target())
    assert np.linalg.norm(targets[1] - targets[0]) > 0.05


def test_the_explore_target_is_only_the_explores():
    policy = make_policy()
    assert policy.explore_target() is None  # no observation yet
    act(policy, features())
    assert policy.explore_target() is not None
    act(policy, seen(DESIRED, contiguity=4, corners=TRIANGLE))
    assert policy.phase() == Phase.REACH and policy.explore_target() is None


def test_the_place_slows_in_its_zones_and_lets_go_where_it_stalls():
    """The object's bottom 2 cm over the table: the approach speed; 5 mm: the contact speed,
    and where the cups then move less than a quarter of that speed's step (50 um in 0.02 s),
    it touches: release. Moving 0.2 mm a step it goes on."""
    layout = FeatureLayout(8, goal=True, place_target=True)
    space = spaces.Box(-1, 1, (layout.size,), np.float32)

    def placing(height_m):
        vec = np.zeros(layout.size, np.float32)
        held = {"cup1_contact": 1.0, "cup2_contact": 1.0, "attached": 1.0, "suction": 1.0}
        vec[: LAYOUT.size] = cups_at(height_m, **held)
        return vec

    policy = EBVSPolicy(space, spaces.Box(-1, 1, (5,), np.float32), None, GEOMETRY, layout)
    policy.predict(placing(0.3)[None])
    policy._states[0].phase = Phase.DESCEND
    act(policy, placing(0.06))  # attached at 6 cm
    policy._states[0].phase = Phase.PLACE
    assert act(policy, placing(0.08))[2] == pytest.approx(0.3)  # 0.03 m/s of 0.1
    act(policy, placing(0.08))  # held up above the contact zone: no stall test there
    assert policy.phase() == Phase.PLACE
    assert act(policy, placing(0.065))[2] == pytest.approx(0.1)  # 0.01 m/s
    assert act(policy, placing(0.0648))[2] == pytest.approx(0.1)  # 0.2 mm on: still placing
    assert policy.phase() == Phase.PLACE
    released = act(policy, placing(0.06478))  # 20 um: stalled on the table
    assert policy.phase() == Phase.RELEASE and released[4] == -1.0


def test_from_env_builds_on_dict_envs_with_the_given_config_and_refuses_others(make_env):
    config = EBVSPolicyConfig(gain_per_s=5.0)
    policy = EBVSPolicy.from_env(make_env("ebvs_gym/EBVSReach-v1", obs_mode="dict"), config)
    assert policy.config is config
    says = (
        r"^EBVSPolicy reads the 'features' observation: make the env with "
        r"obs_mode='features' or 'dict', not None$"
    )
    with pytest.raises(ValueError, match=says):
        EBVSPolicy.from_env(make_env("CartPole-v1"))


def test_from_env_acts_as_ebvs_eval_does_on_pick_v1(make_env):
    """`EBVSPolicy.from_env` takes the layout, geometry (the cups' twist reference, the 0.1 s
    period) and config from a v1 env: the actions of ``ebvs-eval --policy ebvs``'s policy,
    and of the construction it had before from_env, on the same seeded steps."""
    from ebvs_gym.train.agents import load_policy

    env = make_env("ebvs_gym/EBVSPick-v1", obs_mode="features")
    config = env.unwrapped.config
    policies = [
        EBVSPolicy.from_env(env),
        load_policy("ebvs", env),
        EBVSPolicy(
            env.observation_space, env.action_space, EBVSPolicyConfig(),
            ServoGeometry.nominal(config), env.unwrapped.layout,
        ),
    ]  # fmt: skip
    assert policies[0].geometry.reference == "cups"
    assert policies[0].geometry.control_period_s == config.control_period_s == 0.1
    obs, _ = env.reset(seed=3)
    start = np.ones(1, dtype=bool)
    for _ in range(6):
        actions = [p.predict(obs, episode_start=start)[0] for p in policies]
        for action in actions[1:]:
            np.testing.assert_array_equal(action, actions[0])
        start[:] = False
        obs, *_ = env.step(actions[0])
    with pytest.raises(ValueError, match="obs_mode='features' or 'dict', not 'state'"):
        EBVSPolicy.from_env(make_env("ebvs_gym/EBVSPick-v1", obs_mode="state"))


def test_a_v1_space_without_its_layout_is_told_to_use_from_env():
    layout = FeatureLayout(8, goal=True)
    space = spaces.Box(-1, 1, (layout.size,), np.float32)
    with pytest.raises(ValueError, match=r"fit no v0 layout .* use EBVSPolicy\.from_env\(env\)"):
        EBVSPolicy(space, spaces.Box(-1, 1, (5,), np.float32))


@pytest.mark.parametrize("resume", [False, True])
def test_once_lost_the_sweep_starts_anew_where_the_camera_is_or_goes_on(resume):
    config = EBVSPolicyConfig(resume_sweep=resume)
    policy = make_policy(config)
    act(policy, features())
    first = policy.explore_target()
    act(policy, seen((60, 50), contiguity=3))
    assert policy.phase() == Phase.REACH
    # Lost (no valid centroid) for longer than lost_after_s, while the camera has moved to the
    # far corner of the region: a new sweep would enter at the lane end nearest it.
    moved = {"gripper_x": 0.9, "gripper_y": 0.9}
    steps = int(np.ceil(config.lost_after_s / GEOMETRY.control_period_s)) + 1
    for _ in range(steps):
        act(policy, features(**moved))
    assert policy.phase() == Phase.EXPLORE
    act(policy, features(**moved))
    again = policy.explore_target()
    assert np.array_equal(again, first) == resume
    fresh = make_policy()
    act(fresh, features(**moved))
    assert np.array_equal(again, fresh.explore_target()) != resume


@pytest.mark.parametrize("sweep_on_s", [0.0, 0.5])
def test_once_lost_the_sweep_goes_on_for_a_while_before_the_next_reach(sweep_on_s):
    config = EBVSPolicyConfig(resume_sweep=True, sweep_on_after_loss_s=sweep_on_s)
    policy = make_policy(config)
    act(policy, seen((60, 50), contiguity=3))
    assert policy.phase() == Phase.REACH
    dt = GEOMETRY.control_period_s
    for _ in range(int(np.ceil(config.lost_after_s / dt)) + 1):
        act(policy, features())
        if policy.phase() == Phase.EXPLORE:  # lost: this step swept already
            break
    assert policy.phase() == Phase.EXPLORE
    # The loss's own step swept on for one period: the next steps pass a valid centroid over
    # until sweep_on_s has gone by since the loss.
    held = max(round(sweep_on_s / dt) - 1, 0)
    for _ in range(held):
        action = act(policy, seen((60, 50), contiguity=3))
        assert policy.phase() == Phase.EXPLORE
        assert np.linalg.norm(action[:2] * 0.15) == pytest.approx(0.15, rel=1e-3)  # full speed
    act(policy, seen((60, 50), contiguity=3))
    assert policy.phase() == Phase.REACH


@pytest.mark.parametrize("coast", [False, True])
def test_an_object_out_of_sight_in_a_reach_stops_the_camera_or_keeps_its_twist(coast):
    config = EBVSPolicyConfig(coast_while_unseen=coast)
    policy = make_policy(config)
    act(policy, seen((200, 150), contiguity=3))
    first = act(policy, seen((200, 150), contiguity=3))
    last = act(policy, seen((180, 60), contiguity=3))  # another error: another twist
    assert policy.phase() == Phase.REACH and not np.allclose(last[:2], first[:2])
    steps = round(config.lost_after_s / GEOMETRY.control_period_s)  # 20 (a sum's rounding)
    for _ in range(steps - 1):
        unseen = act(policy, features())
        assert policy.phase() == Phase.REACH
        np.testing.assert_array_equal(unseen[:4], last[:4] if coast else np.zeros(4))
    act(policy, features())
    act(policy, features())
    assert policy.phase() == Phase.EXPLORE  # lost after lost_after_s all the same


LOOK_THEN_MOVE = EBVSPolicyConfig(servo_point="image_centre")


@pytest.mark.parametrize(
    "settings", [{"calibrate_turn_deg": 0.5}, {"pcc_correction_m": (0.001, 0.0)}]
)
def test_look_then_move_refuses_p_ccs_calibration(settings):
    says = (
        r"^servo_point 'image_centre' does not servo p_cc, so p_cc's calibration "
        r"\(calibrate_turn_deg, pcc_correction_m\) has no use with it$"
    )
    with pytest.raises(ValueError, match=says):
        make_v1_policy(dataclasses.replace(LOOK_THEN_MOVE, **settings))


def test_look_then_move_needs_v1s_goal_block():
    with pytest.raises(ValueError, match="only v1's features carry"):
        make_policy(LOOK_THEN_MOVE)


def test_look_then_move_servos_the_object_onto_the_image_centre():
    """With servo_point "image_centre" the reach centres the object on the optical axis, not
    on p_cc: centred there it aligns; seen at p_cc it moves the camera on towards it."""
    at_centre = [(120.0 + 30 * np.cos(a), 90.0 + 30 * np.sin(a)) for a in (0.3, 2.4, 4.5)]
    policy = make_v1_policy(LOOK_THEN_MOVE)
    for _ in range(1 + 5):
        act(policy, v1(seen((120.0, 90.0), contiguity=4, corners=at_centre)))
    assert policy.phase() == Phase.ALIGN
    policy = make_v1_policy(LOOK_THEN_MOVE)
    act(policy, v1(seen(DESIRED, contiguity=4, corners=TRIANGLE)))
    action = act(policy, v1(seen(DESIRED, contiguity=4, corners=TRIANGLE)))
    assert policy.phase() == Phase.REACH
    assert action[0] > 0 and action[1] == pytest.approx(0.0, abs=1e-6)  # right, onto the axis


@pytest.mark.parametrize("servo_point", ["p_cc", "image_centre"])
def test_look_then_move_descends_onto_the_estimate_it_started_from(servo_point):
    """The descent of "image_centre" follows its first goal estimate, kept in the world as
    the cups move, not the later ones; p_cc's follows each new estimate."""
    config = dataclasses.replace(
        LOOK_THEN_MOVE, servo_point=servo_point, descend_centring_within_m=0.1
    )
    policy = make_v1_policy(config)

    def step(offset_mm, cups_x_mm):
        cups = features(gripper_x=cups_x_mm / 1000.0 / 0.5)  # over half the 1 m workspace
        return act(policy, v1(cups, offset_mm))

    step((8.0, -4.0), 0.0)
    policy._states[0].phase = Phase.DESCEND
    first = step((8.0, -4.0), 0.0)  # 3/s x (8, -4) mm, in action units of 0.15 m/s
    np.testing.assert_allclose(first[:2], [0.024 / 0.15, -0.012 / 0.15], rtol=1e-3)
    # The cups 4 mm on along the world's x (the camera's x at yaw 0), a new estimate of 0.
    later = step((0.0, 0.0), 4.0)
    want = [0.012 / 0.15, -0.012 / 0.15] if servo_point == "image_centre" else [0.0, 0.0]
    np.testing.assert_allclose(later[:2], want, rtol=1e-3, atol=1e-6)


@pytest.mark.parametrize("servo_point", ["p_cc", "image_centre"])
def test_only_p_ccs_descent_gates_its_estimate(servo_point):
    """An estimate 60 mm off, past the default window of 8 mm: p_cc's descent takes it for a
    close view's false corners and goes straight down; image_centre's starts that far off
    (the cups' offset from the optical axis) by design, and follows it."""
    policy = make_v1_policy(dataclasses.replace(LOOK_THEN_MOVE, servo_point=servo_point))
    act(policy, v1(features(), (60.0, 0.0)))
    policy._states[0].phase = Phase.DESCEND
    action = act(policy, v1(features(), (60.0, 0.0)))
    # 3/s x 60 mm saturates at the approach speed, 0.03 of v1's 0.15 m/s
    want = [0.2, 0.0] if servo_point == "image_centre" else [0.0, 0.0]
    np.testing.assert_allclose(action[:2], want, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize(("cups_height_m", "lowered"), [(0.4, True), (0.2, False)])
def test_the_reach_lowers_while_the_cups_are_above_the_floor(cups_height_m, lowered):
    config = EBVSPolicyConfig(reach_lowering_speed_m_s=0.05, reach_lowering_floor_m=0.3)
    policy = make_policy(config)
    gripper_z = cups_height_m / 0.4 - 1.0  # over the working height, minus 1
    explore = act(policy, features(gripper_z=gripper_z))
    assert explore[2] == 0.0  # not while exploring
    act(policy, seen((200, 150), contiguity=3, gripper_z=gripper_z))
    assert policy.phase() == Phase.REACH
    action = act(policy, seen((200, 150), contiguity=3, gripper_z=gripper_z))
    assert action[2] == pytest.approx(0.5 if lowered else 0.0)  # 0.05 m/s of v0's 0.1
