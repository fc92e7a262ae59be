"""Benchmark: rendering frames of the real scene, and what the event model adds to that cost.

Figures (targets): "render rate of a 240 x 180 frame of the real scene, one thread, >= 600
frames/s" and "the event model adds at most 25 % to the cost of rendering the frames it
consumes". The scene is :class:`ebvs_gym.sim.Scene` with its defaults (4x MSAA, no shadows,
headlight off), drawn as the env's sensor draws it (only ``EVENT_CAMERA_GEOM_GROUPS``: table,
object, cups); the camera follows the fixed sweep of ``common.py`` (0.1 m/s, 0.5 m up, over
the object and back). The frames are the ones the env would render: the arm is driven by the
inner loop through the sweep and a state is kept at each frame that
:meth:`EventSensor.plan <ebvs_gym.envs.sensor.EventSensor.plan>` asks for (about one pixel of
image motion apart). Those states are then replayed (kinematics only, not timed) into
``bench_event_model.measure``, which times :class:`~ebvs_gym.camera.FrameRenderer` and
``EventSimulator(DVSConfig(), 240, 180).step`` frame by frame; medians over repeats.

Run on one core::

    LP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 MUJOCO_GL=egl taskset -c 0 \\
        python bench/bench_render_scene.py [--frames 300] [--repeats 7] [--preset default]
"""

from __future__ import annotations

import argparse
import itertools

import ebvs_gym  # noqa: F401  (sets MUJOCO_GL=egl when unset, before mujoco is imported)

# isort: split
import functools

import bench_event_model
import mujoco
import numpy as np
from common import machine_line, place_object_under_sweep, sweep_twists, warn_unless_one_core

from ebvs_gym.camera import DVSConfig, FrameRenderer, SamplingConfig
from ebvs_gym.envs.config import EnvConfig
from ebvs_gym.envs.sensor import EventSensor
from ebvs_gym.sim import Scene
from ebvs_gym.sim.model import EVENT_CAMERA_GEOM_GROUPS


def record_sweep_states(scene: Scene, n_frames: int) -> tuple[np.ndarray, int]:
    """Drive the fixed sweep (repeated as needed) and keep the state at each planned frame.

    Args:
        scene: the scene, reset, with the object placed under the sweep.
        n_frames: frames wanted after the first.

    Returns:
        (qpos of the ``n_frames + 1`` frames, (n_frames + 1, nq)), the median frame interval
        in µs.
    """
    env_config = EnvConfig()
    # The sensor only plans here (no frame is rendered, no GL context is made).
    planner = EventSensor(scene, DVSConfig(), SamplingConfig())
    states, times = [scene.data.qpos.copy()], [scene.data.time]
    for twist in itertools.cycle(sweep_twists(env_config.control_period_s)):
        scene.arm.command_twist(twist)
        chunks, rest = planner.plan(env_config.substeps, twist)
        for k in chunks:
            scene.step(k)
            states.append(scene.data.qpos.copy())
            times.append(scene.data.time)
        if rest:
            scene.step(rest)
        if len(states) > n_frames:
            break
    interval_us = round(float(np.median(np.diff(times[: n_frames + 1]))) * 1e6)
    return np.array(states[: n_frames + 1]), interval_us


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--preset", default="default", choices=DVSConfig.PRESETS)
    args = parser.parse_args(argv)
    warn_unless_one_core()

    scene = Scene()
    place_object_under_sweep(scene)
    states, interval_us = record_sweep_states(scene, args.frames)
    model, data = scene.model, scene.data

    def move(t_s: float) -> None:
        data.qpos[:] = states[round(t_s * 1e6 / interval_us)]
        mujoco.mj_forward(model, data)

    # The flange camera draws only the geom groups it can see (EventSensor does the same);
    # bench_event_model.measure builds a plain FrameRenderer, so hand it one that does.
    bench_event_model.FrameRenderer = functools.partial(
        FrameRenderer, geom_groups=EVENT_CAMERA_GEOM_GROUPS
    )
    cam = scene.config.camera
    result = bench_event_model.measure(
        model, data, "event_camera", move,
        config=DVSConfig.preset(args.preset), interval_us=interval_us,
        n_frames=args.frames, repeats=args.repeats, width=cam.width, height=cam.height,
    )  # fmt: skip
    samples = model.vis.quality.offsamples
    where = f"{cam.width}x{cam.height}, {samples}x MSAA, real scene, preset {args.preset}"
    print(machine_line())
    print(
        f"{where}: {args.frames} frames of the fixed sweep, ~{interval_us} µs apart, "
        f"median of {args.repeats}:"
    )
    for key, value in result.items():
        print(f"  {key:18s} {value:12.3f}")
    print("\nbench/RESULTS.md lines:")
    print(f"| render rate ({where}, one thread) | {result['render_fps']:.0f} frames/s | >= 600 |")
    print(f"| event model cost / render cost ({where}) | {result['ratio']:.1%} | <= 25 % |")


if __name__ == "__main__":
    main()
