"""Benchmark: a camera sweeping over an object with events on, against real time.

Figure (target): "A camera sweeping at 0.1 m/s, 0.5 m above the table, over an object, events
on, one thread: at least 10x real time". The scene is :class:`ebvs_gym.sim.Scene` (defaults)
and the sensor the env's :class:`~ebvs_gym.envs.sensor.EventSensor` (``DVSConfig()``,
``SamplingConfig()``), driven as ``EBVSEnv._simulate`` drives them: per 20 ms control step the
sweep's twist goes to the inner loop, the sensor plans the substeps into chunks, and a frame is
rendered and turned into events after each chunk. Perception, observations and rewards are
left out. One untimed sweep first (GL context, numba dispatch, the object's first frame), then
``--repeats`` timed sweeps (out and back, the same path each time); medians.

Run on one core::

    LP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 MUJOCO_GL=egl taskset -c 0 \\
        python bench/bench_sweep.py [--repeats 7]
"""

from __future__ import annotations

import argparse
import time

import ebvs_gym  # noqa: F401  (sets MUJOCO_GL=egl when unset, before mujoco is imported)

# isort: split
import numpy as np
from common import (
    machine_line,
    median_of,
    place_object_under_sweep,
    sweep_twists,
    warn_unless_one_core,
)

from ebvs_gym.camera import DVSConfig, SamplingConfig
from ebvs_gym.envs.config import EnvConfig
from ebvs_gym.envs.sensor import EventSensor
from ebvs_gym.sim import Scene


def run_sweep(scene: Scene, sensor: EventSensor, twists: np.ndarray, substeps: int) -> int:
    """Drive one sweep, control step by control step, as the env does; returns the events."""
    n_events = 0
    for twist in twists:
        scene.arm.command_twist(twist)
        chunks, rest = sensor.plan(substeps, twist)
        for k in chunks:
            scene.step(k)
            sensor.capture()
        if rest:
            scene.step(rest)
        if not chunks and sensor.still:
            sensor.advance()
        n_events += len(sensor.collect())
    return n_events


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)
    warn_unless_one_core()

    env_config = EnvConfig()
    scene = Scene()
    place_object_under_sweep(scene)
    sensor = EventSensor(scene, DVSConfig(), SamplingConfig())
    sensor.reset(seed=0)
    twists = sweep_twists(env_config.control_period_s)
    sweep_s = len(twists) * env_config.control_period_s
    height_m = scene.camera_height_m()
    run_sweep(scene, sensor, twists, env_config.substeps)  # warm-up, not timed

    rows = []
    for _ in range(args.repeats):
        frames0 = sensor.frames_rendered
        start = time.perf_counter()
        n_events = run_sweep(scene, sensor, twists, env_config.substeps)
        wall_s = time.perf_counter() - start
        rows.append((sweep_s / wall_s, (sensor.frames_rendered - frames0) / sweep_s,
                     n_events / sweep_s, n_events / wall_s))  # fmt: skip
    speedup, frames_per_s, events_per_s, events_per_wall_s = (
        median_of([row[i] for row in rows]) for i in range(4)
    )
    sensor.close()

    print(machine_line())
    print(
        f"sweep: {len(twists)} control steps ({sweep_s:.1f} s simulated), "
        f"{env_config.substeps} substeps each, camera {height_m:.3f} m above the table, "
        f"median of {args.repeats}:"
    )
    print(f"  simulated s per wall s   {speedup:10.2f}")
    print(f"  frames per simulated s   {frames_per_s:10.1f}")
    print(f"  events per simulated s   {events_per_s:10.0f}")
    print(f"  events per wall s        {events_per_wall_s:10.0f}")
    print("\nbench/RESULTS.md line:")
    print(
        f"| sweep 0.1 m/s, {height_m:.2f} m up, events on, one thread "
        f"({frames_per_s:.0f} frames and {events_per_s / 1e3:.0f} k events per simulated s) "
        f"| {speedup:.1f}x real time | >= 10x |"
    )


if __name__ == "__main__":
    main()
