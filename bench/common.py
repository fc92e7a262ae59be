"""Shared pieces of the scene and env benchmarks: timing, the machine line and the fixed sweep.

The fixed sweep (the target: "a camera sweeping at 0.1 m/s, 0.5 m above the table, over an
object"): from where the env or scene starts, the camera moves along its own x axis at
``SWEEP_SPEED_M_S`` for ``SWEEP_LENGTH_M``, then back to where it started; the object rests
half-way along that path, so the camera passes right over it twice and it stays in view all
the way (the footprint is about 0.45 m x 0.34 m at 0.46 m depth). Everything is
deterministic: same seed, same frames, events and timings' workload.

This module needs only the standard library and numpy, so ``bench_fetch.py`` (which runs in
the separate Gymnasium-Robotics venv) can import it too.
"""

from __future__ import annotations

import datetime
import importlib.abc
import importlib.machinery
import importlib.util
import os
import platform
import statistics
import subprocess
import sys
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ebvs_gym.sim import Scene

SWEEP_SPEED_M_S = 0.1  # the target's sweep speed
SWEEP_LENGTH_M = 0.15  # ours: out and back is 150 steps of 20 ms (eight fit in one episode)
SWEEP_OBJECT_YAW_RAD = 0.3  # ours: no edge of the object parallel to the motion
ONE_CORE_VARS = ("LP_NUM_THREADS", "NUMBA_NUM_THREADS", "OMP_NUM_THREADS")
ONE_CORE_PREFIX = (
    "LP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 MUJOCO_GL=egl taskset -c 0"
)
# A benchmark run with this variable set imports the package from that checkout (see
# import_from_checkout): how a before/after pair is measured in one run.
CHECKOUT_VAR = "EBVS_BENCH_CHECKOUT"
# Where each package of the distribution lives in a checkout (pyproject.toml's package-dir).
PACKAGE_DIRS = {
    "ebvs_gym": "ebvs_gym",
    "ebvs_gym.train": "train",
    "ebvs_gym.policies": "policies",
    "ebvs_gym.configs": "configs",
}
THIS_CHECKOUT = Path(__file__).resolve().parents[1]


class _CheckoutFinder(importlib.abc.MetaPathFinder):
    """Finds the distribution's packages in one checkout, ahead of any installed copy."""

    def __init__(self, root: Path) -> None:
        self.root = root

    def find_spec(self, name, path=None, target=None) -> importlib.machinery.ModuleSpec | None:
        folder = PACKAGE_DIRS.get(name)
        if folder is None:
            return None
        init = self.root / folder / "__init__.py"
        return importlib.util.spec_from_file_location(
            name, init, submodule_search_locations=[str(init.parent)]
        )


def import_from_checkout() -> None:
    """Import ebvs_gym (and its train, policies, configs) from the checkout that
    ``$EBVS_BENCH_CHECKOUT`` names, else from this one (whatever is installed); call it before
    ebvs_gym is imported. Processes started from this one (SB3's subprocess envs) inherit the
    variable, and re-run the script that calls it.

    Raises:
        SystemExit: the variable names no checkout of the package.
    """
    root = os.environ.get(CHECKOUT_VAR, str(THIS_CHECKOUT))
    if not (Path(root) / "ebvs_gym" / "__init__.py").is_file():
        raise SystemExit(f"{CHECKOUT_VAR}={root} is not a checkout of ebvs-gym")
    sys.meta_path.insert(0, _CheckoutFinder(Path(root).resolve()))


def run_in_checkout(checkout: Path, script: Path, args: list[str]) -> str:
    """Run a benchmark script with the package imported from ``checkout``; its stdout.

    Raises:
        SystemExit: the run failed (its stderr is shown).
    """
    env = {**os.environ, CHECKOUT_VAR: str(checkout)}
    command = [sys.executable, str(script), *args]
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"{script.name} in {checkout} failed ({done.returncode}):\n{done.stderr}")
    return done.stdout


def median_of(values: list[float]) -> float:
    """The median, with a clear error for an empty list."""
    if not values:
        raise ValueError("no values to take the median of (repeats must be >= 1)")
    return statistics.median(values)


def time_repeats(run: Callable[[], object], repeats: int) -> list[float]:
    """Wall seconds of each of ``repeats`` calls of ``run`` (time.perf_counter).

    Raises:
        ValueError: repeats < 1.
    """
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    seconds = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        seconds.append(time.perf_counter() - start)
    return seconds


class StageTimer:
    """Times named stages by wrapping methods of live objects (for a cost breakdown).

    ``wrap(obj, "method", "stage")`` shadows the bound method with a timed one on that
    instance only; ``restore()`` removes the shadows. Wrapped stages must not call each other,
    or a nested stage is counted twice.
    """

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self._wrapped: list[tuple[object, str]] = []

    def wrap(self, obj: object, method: str, stage: str) -> None:
        """Time every call of ``obj.method`` under ``stage``."""
        original = getattr(obj, method)
        seconds = self.seconds
        seconds.setdefault(stage, 0.0)  # the table lists stages in the order they were wrapped

        def timed(*args, **kwargs):
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                seconds[stage] += time.perf_counter() - start

        setattr(obj, method, timed)
        self._wrapped.append((obj, method))

    def clear(self) -> None:
        """Zero every stage's time."""
        for stage in self.seconds:
            self.seconds[stage] = 0.0

    def restore(self) -> None:
        """Put the original methods back."""
        for obj, method in reversed(self._wrapped):
            delattr(obj, method)
        self._wrapped.clear()


def breakdown_table(seconds: dict[str, float], total_s: float, n_steps: int) -> str:
    """A Markdown table of each stage's ms per step and share of ``total_s``, plus "other"."""
    rows = [*seconds.items(), ("other", total_s - sum(seconds.values()))]
    lines = ["| stage | ms/step | % |", "| --- | ---: | ---: |"]
    for stage, s in rows:
        lines.append(f"| {stage} | {1e3 * s / n_steps:.3f} | {100 * s / total_s:.1f} |")
    lines.append(f"| total | {1e3 * total_s / n_steps:.3f} | 100.0 |")
    return "\n".join(lines)


def machine_line() -> str:
    """Date, cores, affinity, load average and thread limits: what a figure was measured on."""
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    cores = sorted(os.sched_getaffinity(0))
    threads = " ".join(f"{name}={os.environ.get(name, 'unset')}" for name in ONE_CORE_VARS)
    return (
        f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M UTC}, "
        f"{platform.node()}, nproc {os.cpu_count()}, affinity {cores}, load average {load}, "
        f"{threads}, MUJOCO_GL={os.environ.get('MUJOCO_GL', 'unset')}"
    )


def warn_unless_one_core() -> None:
    """Print a warning when the process may use more than one core."""
    many = len(os.sched_getaffinity(0)) > 1
    unset = [name for name in ONE_CORE_VARS if os.environ.get(name) != "1"]
    if many or unset:
        print(f"warning: not pinned to one core; run as: {ONE_CORE_PREFIX} python ...")


def sweep_twists(control_period_s: float) -> np.ndarray:
    """The fixed sweep as one camera twist (6,) per control step: out along x, then back.

    Returns:
        (2 n, 6) twists (m/s, rad/s), camera frame, n = SWEEP_LENGTH_M / (speed * period).
    """
    n = round(SWEEP_LENGTH_M / (SWEEP_SPEED_M_S * control_period_s))
    twists = np.zeros((2 * n, 6))
    twists[:n, 0] = SWEEP_SPEED_M_S
    twists[n:, 0] = -SWEEP_SPEED_M_S
    return twists


def place_object_under_sweep(scene: Scene, shape: str | None = None) -> np.ndarray:
    """Put the object (the scene config's default shape and size) half-way along the sweep.

    Args:
        scene: an ``ebvs_gym.sim.Scene`` with the camera where the sweep starts.
        shape: the prism to use; the scene config's default shape when None.

    Returns:
        The object's centroid xy (2,), world.
    """
    shape = shape or scene.config.object.default_shape
    prism = scene.config.object.prism(shape)
    rotation, centre = scene.camera_pose()
    direction = rotation[:2, 0] / np.linalg.norm(rotation[:2, 0])  # the camera's x, in world xy
    xy = centre[:2] + direction * SWEEP_LENGTH_M / 2
    scene.object.set(shape, prism.circumradius_m, prism.height_m, xy, SWEEP_OBJECT_YAW_RAD)
    return xy
