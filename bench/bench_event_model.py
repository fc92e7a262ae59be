"""Benchmark: what the event model adds to the cost of rendering the frames it consumes.

Figure (target): "The event model adds at most 25 % to the cost of rendering the frames it
consumes (one run, same frames, ratio)". Each repeat renders N frames of a camera moving
over a scene with :class:`~ebvs_gym.camera.FrameRenderer` and feeds each, as it comes, to
:meth:`EventSimulator.step <ebvs_gym.camera.EventSimulator.step>`, timing the two apart;
the figures are medians over the repeats. Frames are spaced by the adaptive-sampling rule
(about one pixel of image motion per frame).

By default the scene is built here (a plane and a few dark prisms under a camera moving at
the paper's 0.15 m/s, 0.5 m up). :func:`measure` takes any model, data, camera name and
a callable that moves the camera, so the real scene can be measured the same way.

Run on one core::

    LP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 MUJOCO_GL=egl taskset -c 0 \\
        python bench/bench_event_model.py [--frames 300] [--repeats 7] [--preset default]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable

import ebvs_gym  # noqa: F401  (sets MUJOCO_GL=egl when unset, before mujoco is imported)

# isort: split
import mujoco
import numpy as np

from ebvs_gym.camera import DVSConfig, EventSimulator, FrameRenderer, SamplingConfig
from ebvs_gym.camera.sampling import frames_for_interval, image_motion_bound_px_per_s

WIDTH, HEIGHT = 240, 180  # DAVIS240C
FOCAL_PX = 243.0  # DAVIS240C pixel 18.5 µm, 4.5 mm lens
HEIGHT_M = 0.5  # camera above the table
SPEED_M_S = 0.15  # the paper's largest in-plane speed (the action's full scale)


def _prism(name: str, sides: int, radius: float, height: float) -> str:
    angles = 2 * np.pi * np.arange(sides) / sides
    ring = [(radius * np.cos(a), radius * np.sin(a)) for a in angles]
    vertices = [f"{x:.4f} {y:.4f} {z:.4f}" for z in (0.0, height) for x, y in ring]
    return f'<mesh name="{name}" vertex="{" ".join(vertices)}"/>'


def default_scene() -> tuple[mujoco.MjModel, mujoco.MjData, str, Callable[[float], None]]:
    """A light plane with dark prisms, and a camera gliding over them.

    Returns:
        (model, data, camera name, move) where ``move(t_s)`` puts the camera where it is
        ``t_s`` seconds into its sweep (and runs the kinematics).
    """
    fovy_deg = math.degrees(2 * math.atan(HEIGHT / 2 / FOCAL_PX))
    prisms = [
        ("triangle", 3, 0.05, -0.10, 0.02, 0.3, 0.10),
        ("rectangle", 4, 0.05, 0.00, -0.04, 0.1, 0.25),
        ("pentagon", 5, 0.05, 0.12, 0.05, 0.7, 0.15),
        ("triangle", 3, 0.05, 0.25, -0.03, 1.2, 0.30),
        ("pentagon", 5, 0.05, 0.38, 0.02, 0.2, 0.12),
    ]
    bodies = "\n".join(
        f'<body pos="{x} {y} 0" euler="0 0 {yaw}"><geom type="mesh" mesh="{mesh}" '
        f'rgba="{grey} {grey} {grey} 1" material="matte"/></body>'
        for mesh, _, _, x, y, yaw, grey in prisms
    )
    xml = f"""
    <mujoco>
      <visual>
        <global offwidth="{WIDTH}" offheight="{HEIGHT}"/>
        <quality offsamples="4" shadowsize="0"/>
        <headlight active="0"/>
      </visual>
      <asset>
        {_prism("triangle", 3, 0.05, 0.04)}
        {_prism("rectangle", 4, 0.05, 0.04)}
        {_prism("pentagon", 5, 0.05, 0.04)}
        <material name="matte" specular="0" shininess="0"/>
      </asset>
      <worldbody>
        <light pos="0 0 3" dir="0 0 -1" directional="true" castshadow="false"
               diffuse="0.7 0.7 0.7" ambient="0.3 0.3 0.3" specular="0 0 0"/>
        <geom type="plane" size="3 3 0.1" rgba="0.75 0.75 0.75 1" material="matte"/>
        {bodies}
        <body name="camera_mount" mocap="true" pos="-0.2 0 {HEIGHT_M}">
          <camera name="event_camera" fovy="{fovy_deg:.4f}"/>
        </body>
      </worldbody>
    </mujoco>
    """
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    heading = np.array([np.cos(0.2), np.sin(0.2), 0.0])  # not along an edge

    def move(t_s: float) -> None:
        data.mocap_pos[0] = np.array([-0.2, 0.0, HEIGHT_M]) + SPEED_M_S * t_s * heading
        mujoco.mj_forward(model, data)

    return model, data, "event_camera", move


def frame_interval_us(speed_m_s: float, min_depth_m: float, control_step_s: float = 0.02) -> int:
    """The frame spacing adaptive sampling picks for an in-plane camera speed."""
    bound = image_motion_bound_px_per_s(
        [speed_m_s, 0.0, 0.0], np.zeros(3), min_depth_m, FOCAL_PX, WIDTH, HEIGHT
    )
    n = frames_for_interval(bound, control_step_s, SamplingConfig())
    return round(control_step_s * 1e6 / n)


def measure(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    camera: str,
    move: Callable[[float], None],
    *,
    config: DVSConfig,
    interval_us: int,
    n_frames: int = 300,
    repeats: int = 7,
    width: int = WIDTH,
    height: int = HEIGHT,
) -> dict[str, float]:
    """Median render and event-model costs over repeats of the same N frames.

    Args:
        model: the MuJoCo model (offscreen buffer and multisampling as it sets them).
        data: its data.
        camera: the camera to render.
        move: ``move(t_s)`` sets the scene at ``t_s`` seconds (not timed).
        config: the event model.
        interval_us: time between frames.
        n_frames: frames per repeat.
        repeats: repeats; medians are reported.
        width: image width.
        height: image height.

    Returns:
        render_ms, events_ms (per frame), ratio (event model / render), render_fps,
        events_per_frame and events_per_s (step throughput), all medians.
    """
    with FrameRenderer(model, data, camera, width, height) as renderer:
        move(0.0)
        renderer.render()  # creates the GL context: not timed
        sim = EventSimulator(config, width, height, seed=0)
        sim.reset(renderer.render(), 0)
        sim.step(renderer.render(), interval_us)  # numba dispatch warm-up
        frame = np.empty((height, width), np.float32)
        rows = []
        for _ in range(repeats):
            move(0.0)
            sim.reset(renderer.render(out=frame), 0, seed=0)
            render_s = events_s = 0.0
            n_events = 0
            # Each frame goes to the event model as soon as it is rendered, as in the env;
            # alternating also exposes both to the same machine load.
            for i in range(1, n_frames + 1):
                move(i * interval_us * 1e-6)
                start = time.perf_counter()
                renderer.render(out=frame)
                rendered = time.perf_counter()
                n_events += sim.step(frame, i * interval_us).size
                render_s += rendered - start
                events_s += time.perf_counter() - rendered
            rows.append(
                {
                    "render_ms": 1e3 * render_s / n_frames,
                    "events_ms": 1e3 * events_s / n_frames,
                    "ratio": events_s / render_s,
                    "render_fps": n_frames / render_s,
                    "events_per_frame": n_events / n_frames,
                    "events_per_s": n_events / events_s,
                }
            )
    return {key: statistics.median(row[key] for row in rows) for key in rows[0]}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--preset", default="default", choices=DVSConfig.PRESETS)
    args = parser.parse_args(argv)

    model, data, camera, move = default_scene()
    interval_us = frame_interval_us(SPEED_M_S, min_depth_m=HEIGHT_M - 0.04)
    result = measure(
        model, data, camera, move,
        config=DVSConfig.preset(args.preset), interval_us=interval_us,
        n_frames=args.frames, repeats=args.repeats,
    )  # fmt: skip
    samples = model.vis.quality.offsamples
    print(
        f"{WIDTH}x{HEIGHT}, {samples}x MSAA, preset {args.preset!r}, {args.frames} frames "
        f"{interval_us} µs apart, median of {args.repeats}:"
    )
    for key, value in result.items():
        print(f"  {key:18s} {value:12.3f}")
    where = f"{WIDTH}x{HEIGHT}, {samples}x MSAA, preset {args.preset}"
    print("\nbench/RESULTS.md lines:")
    print(f"| event model cost / render cost ({where}) | {result['ratio']:.1%} | <= 25 % |")
    print(f"| render rate ({where}) | {result['render_fps']:.0f} frames/s | >= 600 |")
    print(
        f"| EventSimulator.step throughput ({where}) | "
        f"{result['events_per_s'] / 1e6:.2f} Mev/s at {result['events_per_frame']:.0f} "
        f"events/frame | |"
    )


if __name__ == "__main__":
    main()
