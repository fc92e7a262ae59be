"""Corner detectors: the interface the pipeline calls, and a registry of them by name.

A detector sees each chunk of events that passed the noise filter, in time order, and tells
which are corners and where; it keeps whatever surface it needs itself. The pipeline builds
the one ``PerceptionConfig.detector.name`` names, so a detector of one's own needs no edit
of the package::

    from ebvs_gym.perception.detectors import register_detector

    class EveryTenth:
        def __init__(self, config, width, height): ...
        def reset(self) -> None: ...
        def detect(self, events):
            is_corner = np.arange(events.size) % 10 == 0
            return is_corner, np.stack([events["x"], events["y"]], 1)[is_corner].astype(float)

    register_detector("every_tenth", EveryTenth)
    gym.make("ebvs_gym/EBVSPick-v1", config={"perception": {"detector": {"name": "every_tenth"}}})

(A detector registered in a script reaches vector-env workers only where they import it:
subprocess envs start fresh interpreters.)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from ebvs_gym.perception.eharris import EHarrisDetector
from ebvs_gym.perception.luvharris import LuvHarrisDetector

if TYPE_CHECKING:
    from ebvs_gym.perception.config import DetectorConfig

__all__ = ["CornerDetector", "detector_names", "make_detector", "register_detector"]


@runtime_checkable
class CornerDetector(Protocol):
    """What the pipeline needs of a corner detector."""

    def reset(self) -> None:
        """Forget every event seen (a new episode or stream)."""

    def detect(self, events: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Which of ``events`` (:data:`ebvs_gym.events.EVENT_DTYPE`, time-sorted, filtered) are
        corners: an (N,) bool mask, and the (M, 2) float positions (x, y) px of the M corner
        events, in order (their pixels, or sub-pixel corners)."""


# name -> factory(config, width, height): the config is the whole DetectorConfig, so that a
# detector of one's own can read the shipped detectors' settings or ignore them.
DetectorFactory = Callable[["DetectorConfig", int, int], CornerDetector]
_REGISTRY: dict[str, DetectorFactory] = {
    "eharris": lambda config, width, height: EHarrisDetector(config.eharris, width, height),
    "luvharris": lambda config, width, height: LuvHarrisDetector(config.luvharris, width, height),
}
SHIPPED = ("eharris", "luvharris")


def register_detector(name: str, factory: DetectorFactory, *, replace: bool = False) -> None:
    """Make ``factory(detector_config, width, height)`` the detector called ``name``.

    Raises:
        ValueError: ``name`` is taken (without ``replace``; the shipped ones never), or is
            not a non-empty string.
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"a detector's name is a non-empty string, got {name!r}")
    if name in SHIPPED or (name in _REGISTRY and not replace):
        raise ValueError(
            f"a detector {name!r} is registered already"
            + ("" if name in SHIPPED else "; pass replace=True to replace it")
        )
    _REGISTRY[name] = factory


def detector_names() -> tuple[str, ...]:
    """The names a ``DetectorConfig.name`` may take now."""
    return tuple(_REGISTRY)


def make_detector(config: DetectorConfig, width: int, height: int) -> CornerDetector:
    """The detector ``config.name`` names, for a sensor of ``width`` x ``height``.

    Raises:
        ValueError: no detector of that name, or one that lacks ``reset`` or ``detect``.
    """
    factory = _REGISTRY.get(config.name)
    if factory is None:
        raise ValueError(
            f"no corner detector {config.name!r}; registered: {', '.join(_REGISTRY)} "
            "(ebvs_gym.perception.detectors.register_detector adds one)"
        )
    detector = factory(config, width, height)
    if not isinstance(detector, CornerDetector):
        raise ValueError(
            f"detector {config.name!r} made a {type(detector).__name__}, which lacks "
            "reset() or detect(events)"
        )
    return detector
