"""Benchmark: what the harder scenes of issue 26 cost: events and frames per step, steps/s.

For each scene (plain: the env id's defaults; ``textured``; ``flicker``; both), the env
``gym.make(ENV, obs_mode="dict", config=...)`` is reset with seed 0, the object is put under
the fixed sweep of ``common.py`` (0.1 m/s along the camera's x, out and back, suction off),
one untimed sweep runs (GL context, numba, the DVS settling under the light), then
``--repeats`` timed sweeps, each followed by ``--still-steps`` steps of a still camera
(where a steady light fires nothing but the pixels' noise and a flickering one fires on its
own). Printed per scene: the medians over the repeats of events per simulated second and per
step, frames per step and env steps per wall second, for the sweep and the still part. The
plain scene, in the same run, is the reference.

Run on one core::

    LP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 MUJOCO_GL=egl taskset -c 0 \\
        python bench/bench_scene_presets.py [--env ebvs_gym/EBVSPick-v1] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
from common import machine_line, median_of, place_object_under_sweep, sweep_twists

import ebvs_gym  # noqa: F401  (registers the ids)
from ebvs_gym.envs.config import AXES, base_config_of, load_env_config

SCENES = {  # name: the presets laid over the env id's defaults
    "plain": (),
    "textured": ("textured",),
    "flicker": ("flicker",),
    "textured + flicker": ("textured", "flicker"),
}


def make(env_id: str, presets: tuple[str, ...], dvs: str | None) -> gym.Env:
    """The env with ``presets`` laid over its id's defaults (and a DVS preset over them)."""
    base = base_config_of(env_id)
    config = load_env_config(None, base=(*((base,) if isinstance(base, str) else base or ()),
                                         *presets))  # fmt: skip
    if dvs is not None:
        config = config.merged({"dvs": dvs})
    return gym.make(env_id, obs_mode="dict", config=config)


def run(env: gym.Env, actions: np.ndarray) -> tuple[int, int, float]:
    """Step through ``actions``: events, frames and wall seconds."""
    sensor = env.unwrapped.sensor
    frames0, n_events = sensor.frames_rendered, 0
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, info = env.step(action)
        n_events += info["n_events"]
        if terminated or truncated:
            raise RuntimeError(f"the episode ended during the benchmark: {info}")
    return n_events, sensor.frames_rendered - frames0, time.perf_counter() - start


def measure(env: gym.Env, repeats: int, still_steps: int) -> dict[str, list[float]]:
    """Per repeat: events/s (simulated), events/step, frames/step, steps/s, sweep and still."""
    u = env.unwrapped
    action = u.config.action
    free = [AXES.index(axis) for axis in action.free_axes]
    period = u.config.control_period_s
    twists = sweep_twists(period)
    sweep = np.zeros((len(twists), len(free) + 1), np.float32)
    sweep[:, :-1] = twists[:, free] / np.array(action.scales)
    sweep[:, -1] = -1.0
    still = np.zeros((still_steps, len(free) + 1), np.float32)
    still[:, -1] = -1.0
    env.reset(seed=0)
    place_object_under_sweep(u.scene)
    run(env, sweep)
    out: dict[str, list[float]] = {}
    for _ in range(repeats):
        for part, actions in (("sweep", sweep), ("still", still)):
            n_events, frames, seconds = run(env, actions)
            n = len(actions)
            for key, value in (
                ("events/s", n_events / (n * period)),
                ("events/step", n_events / n),
                ("frames/step", frames / n),
                ("steps/s", n / seconds),
            ):
                out.setdefault(f"{part} {key}", []).append(value)
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="ebvs_gym/EBVSPick-v0")
    parser.add_argument("--dvs", default=None, help="a DVS preset over the env's (noisy, ...)")
    parser.add_argument("--repeats", type=int, default=3, help="timed sweeps per scene")
    parser.add_argument("--still-steps", type=int, default=25, help="still steps after each")
    args = parser.parse_args(argv)
    print(machine_line())
    print(f"{args.env}, dvs {args.dvs or 'the env id'}'s, fixed sweep + {args.still_steps} "
          f"still steps, medians of {args.repeats}")  # fmt: skip
    keys = ("events/s", "events/step", "frames/step", "steps/s")
    header = " | ".join(f"{part} {key}" for part in ("sweep", "still") for key in keys)
    print(f"| scene | {header} |")
    print("| --- |" + " ---: |" * 2 * len(keys))
    for name, presets in SCENES.items():
        env = make(args.env, presets, args.dvs)
        figures = measure(env, args.repeats, args.still_steps)
        env.close()
        cells = " | ".join(
            f"{median_of(figures[f'{part} {key}']):.{0 if key != 'frames/step' else 2}f}"
            for part in ("sweep", "still")
            for key in keys
        )
        print(f"| {name} | {cells} |", flush=True)


if __name__ == "__main__":
    main()
