"""Corner detectors plug in: one written here runs in the pipeline and in an env by name."""

from types import SimpleNamespace
from typing import ClassVar

import gymnasium as gym
import numpy as np
import pytest

from ebvs_gym.config import ConfigError
from ebvs_gym.perception import (
    EHarrisConfig,
    EventPipeline,
    LuvHarrisConfig,
    PerceptionConfig,
    register_detector,
)
from ebvs_gym.perception.config import DetectorConfig
from ebvs_gym.perception.detectors import detector_names, make_detector
from ebvs_gym.perception.eharris import EHarrisDetector
from ebvs_gym.perception.luvharris import LuvHarrisDetector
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


def test_register_detector_refuses_names_that_are_not_non_empty_strings():
    for bad in ("", 3, None):
        with pytest.raises(ValueError, match=r"a detector's name is a non-empty string, got"):
            register_detector(bad, Blind)
    assert "" not in detector_names() and 3 not in detector_names()


def test_a_shipped_detector_cannot_be_replaced_and_the_error_says_so_plainly():
    """No hint to pass replace=True for a shipped one (it would not help); a user's name has it."""
    for shipped in ("eharris", "luvharris"):
        with pytest.raises(ValueError, match=rf"^a detector '{shipped}' is registered already$"):
            register_detector(shipped, Blind)
    with pytest.raises(
        ValueError, match=r"^a detector 'blind' is registered already; pass replace=True to "
    ):
        register_detector("blind", Blind)


def test_make_detector_names_what_is_registered_for_an_unknown_name():
    config = SimpleNamespace(name="nope")  # past DetectorConfig's own check, as a stale name is
    with pytest.raises(ValueError, match=r"no corner detector 'nope'; registered: eharris, ") as e:
        make_detector(config, 40, 30)
    assert str(e.value).endswith("(ebvs_gym.perception.detectors.register_detector adds one)")


def test_make_detector_names_the_class_a_factory_made_that_is_no_detector():
    class Stub:
        pass

    register_detector("stub_factory", lambda config, w, h: Stub(), replace=True)
    with pytest.raises(ValueError, match=r"^detector 'stub_factory' made a Stub, which lacks "):
        make_detector(SimpleNamespace(name="stub_factory"), 40, 30)


@pytest.mark.parametrize("name", ["eharris", "luvharris"])
def test_make_detector_builds_the_named_detector_with_its_own_settings(name):
    """Each shipped name gets its own settings (not the other's) and the sensor's width and
    height in that order."""
    config = DetectorConfig(
        name=name,
        eharris=EHarrisConfig(queue_size=17),
        luvharris=LuvHarrisConfig(tos_kernel_size=9),
    )
    detector = make_detector(config, 40, 30)
    kind, settings = {
        "eharris": (EHarrisDetector, config.eharris),
        "luvharris": (LuvHarrisDetector, config.luvharris),
    }[name]
    assert type(detector) is kind and detector.config is settings
    assert (detector.width, detector.height) == (40, 30)


def test_replace_true_makes_the_new_factory_the_one_that_is_built():
    register_detector("swapped_in", Blind, replace=True)
    register_detector("swapped_in", CountingEHarris, replace=True)
    config = DetectorConfig(name="swapped_in")
    assert isinstance(make_detector(config, 40, 30), CountingEHarris)
