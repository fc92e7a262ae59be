"""The features vector: what the env encodes, the layout and the controller's geometry decode
back to pixels, counts and metres (a round trip through the observation)."""

import numpy as np
import pytest
from ebvs_gym.policies import ServoGeometry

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
