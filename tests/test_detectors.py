"""Corner detectors plug in: one written here runs in the pipeline and in an env by name."""

from typing import ClassVar

import gymnasium as gym
import numpy as np
import pytest

from ebvs_gym.config import ConfigError
from ebvs_gym.perception import EventPipeline, PerceptionConfig, register_detector
from ebvs_gym.perception.detectors import detector_names
from ebvs_gym.perception.eharris import EHarrisDetector
from ebvs_gym.testing import polygon_case, polygon_events


class CountingEHarris:
    """eHarris, counting the events it is shown: a user's detector, written outside."""

    instances: ClassVar[list["CountingEHarris"]] = []

    def __init__(self, config, width, height):
        self.inner = EHarrisDetector(config.eharris, width, height)
        self.seen = 0
        CountingEHarris.instances.append(self)

    def reset(self):
        self.inner.reset()

    def detect(self, events):
        self.seen += events.size
        return self.inner.detect(events)


class Blind:
    """Sees no corner at all."""

    def __init__(self, config, width, height):
        pass

    def reset(self):
        pass

    def detect(self, events):
        return np.zeros(events.size, bool), np.empty((0, 2))


register_detector("counting_eharris", CountingEHarris, replace=True)
register_detector("blind", Blind, replace=True)


def pipeline(name):
    return EventPipeline(PerceptionConfig.from_dict({"detector": {"name": name}}), 240, 180)


def test_a_registered_detector_runs_in_the_pipeline():
    template, traj, _ = polygon_case("square", "translation")
    events = polygon_events(template, traj, 0.4)
    ours, theirs, blind = pipeline("eharris"), pipeline("counting_eharris"), pipeline("blind")
    for pipe in (ours, theirs, blind):
        pipe.process(events, until_us=400_000)
    assert isinstance(theirs.detector, CountingEHarris) and theirs.detector.seen > 1000
    assert len(ours.corners) == 4
    np.testing.assert_array_equal(theirs.corners, ours.corners)  # the same detector inside
    assert blind.n_corner_events == 0 and len(blind.corners) == 0


def test_an_env_runs_a_detector_named_in_its_config(make_env):
    CountingEHarris.instances.clear()
    config = {"perception": {"detector": {"name": "counting_eharris"}}}
    env = make_env("ebvs_gym/EBVSReach-v1", obs_mode="features", config=config)
    env.reset(seed=5)  # the object in view at the right edge
    for _ in range(5):
        env.step(np.array([0.5, 0.0, 0.0, 0.0, -1.0], np.float32))
    (detector,) = CountingEHarris.instances
    assert env.unwrapped.perception.detector is detector and detector.seen > 0


def test_detector_names_are_checked_with_clear_errors():
    assert {"eharris", "luvharris", "blind"} <= set(detector_names())
    with pytest.raises(ConfigError, match="'harris' is not one of eharris, luvharris"):
        PerceptionConfig.from_dict({"detector": {"name": "harris"}})
    with pytest.raises(ValueError, match="registered already"):
        register_detector("eharris", Blind, replace=True)
    with pytest.raises(ValueError, match="replace=True"):
        register_detector("blind", Blind)
    register_detector("not_a_detector", lambda config, w, h: object(), replace=True)
    with pytest.raises(ValueError, match="lacks reset"):
        pipeline("not_a_detector")
    with pytest.raises(ConfigError, match="register_detector"):
        gym.make("ebvs_gym/EBVSPick-v0", config={"perception": {"detector": {"name": "x"}}})
