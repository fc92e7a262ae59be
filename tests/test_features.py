"""The features vector: what the env encodes, the layout and the controller's geometry decode
back to pixels, counts and metres (a round trip through the observation)."""

from types import SimpleNamespace

import numpy as np
import pytest
from ebvs_gym.policies import ServoGeometry

from ebvs_gym.envs.features import (
    GOAL,
    MOTION,
    PROPRIOCEPTION,
    SEARCH,
    TARGET,
    FeatureLayout,
    entries_to_pixels,
    pixels_to_entries,
)
from ebvs_gym.perception.pipeline import PerceptionFeatures


@pytest.mark.parametrize("env_id", ["ebvs_gym/EBVSPick-v0", "ebvs_gym/EBVSReach-v1"])
def test_known_perception_round_trips_through_the_features(make_env, env_id):
    env = make_env(env_id, obs_mode="features").unwrapped
    env.reset(seed=1)
    corners = np.array([[150.0, 60.0], [90.0, 70.0], [120.0, 130.0]])  # not in angle order
    known = PerceptionFeatures(
        time_us=1000, centroid=corners.mean(axis=0), centroid_valid=True, corner_age_s=0.25,
        corners=corners, tracking=True, contiguity=4, n_switch=2, n_corner_events=10,
        n_events=100, n_filtered_events=0,
    )  # fmt: skip
    env.perception.features = lambda: known
    named = env.layout.unpack(env._features())
    geometry = ServoGeometry.nominal(env.config)
    centroid = geometry.pixels([named["centroid_x"], named["centroid_y"]])
    np.testing.assert_allclose(centroid, known.centroid, atol=1e-4)  # float32 entries
    assert named["centroid_valid"] == 1.0 and named["tracking"] == 1.0
    assert named["contiguity_count"] == pytest.approx(4)
    assert named["n_switch"] == pytest.approx(np.tanh(2 / 3))
    assert named["corner_age"] == pytest.approx(2 * np.tanh(0.5) - 1)
    decoded = geometry.pixels(named["corners"][named["corner_mask"]])
    angles = np.arctan2(*(decoded - known.centroid).T[::-1])
    assert len(decoded) == 3 and np.all(np.diff(angles) > 0)  # ordered about the centroid
    by_x = np.argsort(decoded[:, 0])
    np.testing.assert_allclose(decoded[by_x], corners[np.argsort(corners[:, 0])], atol=1e-4)
    scene = env.scene
    np.testing.assert_allclose(geometry.gripper_xy(named), scene.gripper.center()[:2], atol=1e-5)
    assert geometry.camera_yaw(named) == pytest.approx(scene.camera_yaw())
    desired = geometry.pixels([named["desired_x"], named["desired_y"]])
    np.testing.assert_allclose(desired, env._desired_point(), atol=1e-4)


def test_pack_places_entries_by_name_and_refuses_what_it_cannot_place():
    from ebvs_gym.envs.features import FeatureLayout

    layout = FeatureLayout(4, goal=True)
    vector = layout.pack({"tracking": 1.0, "goal_dx": -0.5}, np.array([[0.1, 0.2], [0.3, 0.4]]))
    named = layout.unpack(vector)
    assert named["tracking"] == 1.0 and named["goal_dx"] == -0.5 and named["n_switch"] == 0.0
    np.testing.assert_array_equal(named["corners"][:2], [[0.1, 0.2], [0.3, 0.4]])
    assert named["corner_mask"].tolist() == [True, True, False, False]
    with pytest.raises(ValueError, match="'goal_x' is not a feature"):
        layout.pack({"goal_x": 0.0}, np.empty((0, 2)))
    with pytest.raises(ValueError, match="more than K = 4"):
        layout.pack({}, np.zeros((5, 2)))
    with pytest.raises(ValueError, match="corner0_x"):
        layout.pack({"corner0_x": 0.0}, np.empty((0, 2)))


def test_the_controllers_published_reading_is_half_a_pixel_off_the_codec():
    geometry = ServoGeometry.nominal()
    entries = np.array([[0.25, -0.5], [0.0, 0.0]])
    exact = geometry.pixels(entries)
    np.testing.assert_allclose(exact[1], [120.0, 90.0])  # the sensor's centre
    np.testing.assert_allclose(exact - geometry.pixels(entries, "principal_point"), 0.5)


# -- the layout and its codecs, directly --------------------------------------------------------


HEAD = ("centroid_x", "centroid_y", "centroid_valid", "corner_age", "desired_x", "desired_y")
TAIL = ("tracking", "contiguity", "n_switch")


def test_pixels_map_each_image_border_to_its_entry_on_a_sensor_wider_than_high():
    """x over half the width, y over half the height: each border at -1 or 1, the centre 0."""
    size = (240, 180)
    points = np.array([[0, 90], [240, 90], [120, 0], [120, 180], [120, 90], [60, 135]])
    expected = np.array([[-1, 0], [1, 0], [0, -1], [0, 1], [0, 0], [-0.5, 0.5]])
    np.testing.assert_array_equal(pixels_to_entries(points, size), expected)
    np.testing.assert_array_equal(entries_to_pixels(expected, size), points)
    assert pixels_to_entries(points, size).dtype == np.float64
    assert entries_to_pixels(np.array([[1, 1]]), size).dtype == np.float64


def test_the_names_are_head_corners_mask_tail_proprioception_then_the_optional_blocks():
    layout = FeatureLayout(2)
    corners = ("corner0_x", "corner0_y", "corner1_x", "corner1_y", "corner0_valid", "corner1_valid")
    assert layout.names == HEAD + corners + TAIL + PROPRIOCEPTION
    assert layout.size == 6 + 6 + 3 + 9
    assert FeatureLayout(2, goal=True).names == layout.names + GOAL + MOTION + SEARCH
    assert FeatureLayout(2, place_target=True).names == layout.names + TARGET
    both = FeatureLayout(2, goal=True, place_target=True)
    assert both.names == layout.names + GOAL + MOTION + SEARCH + TARGET
    assert both.index("target_dy_fine") == both.size - 1
    assert both.index("centroid_x") == 0 and both.index("corner1_valid") == 11
    assert layout.corners_slice() == slice(6, 10) and layout.mask_slice() == slice(10, 12)
    assert FeatureLayout().corners_slice() == slice(6, 22)
    assert FeatureLayout().mask_slice() == slice(22, 30)
    with pytest.raises(ValueError, match=r"'goal_dx' is not a feature; see FeatureLayout.names"):
        layout.index("goal_dx")


def test_the_layout_of_a_config_reads_k_the_blocks_and_c_th():
    config = SimpleNamespace(
        observation=SimpleNamespace(max_corners=5, goal=True, place_target=True),
        perception=SimpleNamespace(save=SimpleNamespace(contiguity_threshold=7)),
    )
    layout = FeatureLayout.of(config)
    assert layout == FeatureLayout(5, goal=True, contiguity_scale=7, place_target=True)
    assert FeatureLayout().contiguity_scale == 3 and FeatureLayout().max_corners == 8
    assert not FeatureLayout().goal and not FeatureLayout().place_target


@pytest.mark.parametrize("goal", [False, True])
def test_each_named_entry_packs_at_its_index_alone_and_reads_back_there(goal):
    layout = FeatureLayout(3, goal=goal, place_target=True)
    names = [n for n in layout.names if not n.startswith("corner") or n == "corner_age"]
    for name in names:
        vector = layout.pack({name: 0.7}, np.empty((0, 2)))
        assert vector.dtype == np.float64
        assert np.flatnonzero(vector).tolist() == [layout.index(name)], name
        assert vector[layout.names.index(name)] == 0.7
        named = layout.unpack(vector)
        assert named[name] == 0.7
        others = [n for n in names if n != name]
        assert all(named[n] == 0.0 for n in others), name
        assert not named["corner_mask"].any() and not named["corners"].any()


def test_each_corner_packs_at_its_index_and_sets_only_its_mask():
    layout = FeatureLayout(4)
    corners = np.array([[0.1, -0.2], [0.3, -0.4], [0.5, -0.6]])
    for n in range(5):
        vector = layout.pack({}, corners[:n] if n <= 3 else np.vstack([corners, [[0.7, -0.8]]]))
        named = layout.unpack(vector)
        assert named["corner_mask"].tolist() == [True] * n + [False] * (4 - n)
        expected = np.zeros((4, 2))
        expected[: min(n, 3)] = corners[: min(n, 3)]
        if n == 4:
            expected[3] = [0.7, -0.8]
        np.testing.assert_array_equal(named["corners"], expected)
        for i in range(4):  # by name: x then y of corner i
            assert vector[layout.index(f"corner{i}_x")] == expected[i, 0]
            assert vector[layout.index(f"corner{i}_y")] == expected[i, 1]
            assert vector[layout.index(f"corner{i}_valid")] == float(i < n)
        assert np.count_nonzero(vector) == 3 * n  # nothing else written
    flat = layout.pack({}, corners.ravel())  # (2n,) reads as n corners
    np.testing.assert_array_equal(layout.unpack(flat)["corners"][:3], corners)


def test_unpack_reads_a_float32_observation_into_float64_corners():
    """The env's observations are float32; unpack hands its users float64, as pack takes."""
    layout = FeatureLayout(2)
    vector = layout.pack({}, np.array([[0.1, -0.2]])).astype(np.float32)
    named = layout.unpack(vector)
    assert named["corners"].dtype == np.float64
    np.testing.assert_array_equal(named["corners"][0], np.float32([0.1, -0.2]).astype(np.float64))


def test_pack_refuses_corner_entries_by_name_but_not_the_corner_age():
    layout = FeatureLayout(2)
    for name in ("corner0_x", "corner1_y", "corner0_valid"):
        with pytest.raises(ValueError, match=rf"'{name}': the corners are packed from the corners"):
            layout.pack({name: 1.0}, np.empty((0, 2)))
    assert layout.unpack(layout.pack({"corner_age": -0.5}, np.empty((0, 2))))["corner_age"] == -0.5
    with pytest.raises(ValueError, match=r"^3 corners, more than K = 2$"):
        layout.pack({}, np.zeros((3, 2)))
    layout.pack({}, np.zeros((2, 2)))  # K corners fit


def test_unpack_refuses_a_vector_of_another_shape():
    layout = FeatureLayout(2)
    with pytest.raises(ValueError, match=r"shape \(23,\), expected \(24,\)"):
        layout.unpack(np.zeros(23))
    with pytest.raises(ValueError, match=r"shape \(1, 24\), expected \(24,\)"):
        layout.unpack(np.zeros((1, 24)))


def test_the_corner_mask_reads_a_corner_present_above_one_half():
    layout = FeatureLayout(3)
    vector = np.zeros(layout.size)
    vector[layout.mask_slice()] = [0.5, 0.51, 1.0]
    assert layout.unpack(vector)["corner_mask"].tolist() == [False, True, True]
    named = layout.unpack(vector)
    assert "corner0_x" not in named and "corner0_valid" not in named
    assert named["corners"].shape == (3, 2)


@pytest.mark.parametrize("scale", [3, 4])
def test_contiguity_encodes_count_over_c_th_clipped_to_twice_it(scale):
    layout = FeatureLayout(2, contiguity_scale=scale)
    assert layout.encode_contiguity(0) == -1.0
    assert layout.encode_contiguity(scale) == 0.0
    assert layout.encode_contiguity(2 * scale) == 1.0
    assert layout.encode_contiguity(5 * scale) == 1.0  # clipped
    assert layout.encode_contiguity(1) == pytest.approx(1 / scale - 1)
    assert layout.encode_contiguity(-scale) == -1.0
    for count in range(2 * scale + 1):
        assert layout.contiguity_count(layout.encode_contiguity(count)) == pytest.approx(count)
    vector = layout.pack({"contiguity": layout.encode_contiguity(scale + 1)}, np.empty((0, 2)))
    assert layout.unpack(vector)["contiguity_count"] == pytest.approx(scale + 1)


def test_proprioception_is_the_arms_entries_of_each_block():
    plain, goal = FeatureLayout(2), FeatureLayout(2, goal=True)
    place = FeatureLayout(2, goal=True, place_target=True)
    assert plain.proprioception_names == PROPRIOCEPTION
    assert goal.proprioception_names == PROPRIOCEPTION + MOTION + SEARCH
    assert FeatureLayout(2, place_target=True).proprioception_names == PROPRIOCEPTION + TARGET
    assert place.proprioception_names == PROPRIOCEPTION + MOTION + SEARCH + TARGET
    indices = place.proprioception_indices()
    assert [place.names[i] for i in indices] == list(place.proprioception_names)
    assert indices[0] == 6 + 4 + 2 + 3  # after the head, corners, mask and tail
