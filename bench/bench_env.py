"""Benchmark: env steps per second along the fixed sweep, with a breakdown of a step's cost.

Figures (targets): "at least 200 env steps/s on one core" and "at least 2.5x the steps/s of
FetchPickAndPlace rendering an rgb_array at 240 x 180 on one core, measured in one run".
The env is ``gym.make("ebvs_gym/EBVSPick-v0", obs_mode="dict")`` (default config, through
Gymnasium's wrappers), reset with seed 0; the object is then placed under the fixed sweep of
``common.py`` (0.1 m/s along the camera's x, out and back) and the action is that sweep's
constant vx (0.1 / 0.15 of full scale), suction off. One untimed sweep first (GL context, numba
dispatch, the placed object's first frame), then ``--repeats`` timed sweeps in the same
episode (eight sweeps fit in its 1500 steps; each measurement starts a new one the same way);
the median is printed.

The breakdown comes from another episode's sweeps with the stages' methods wrapped in timers (the
wrappers add about a microsecond a call): physics (``Scene.step``), rendering
(``FrameRenderer.render``), event model (``EventSimulator.step``), perception
(``EventPipeline.process``), observation (``EBVSEnv._observation``), the sensor's frame
planning, the inner loop's twist command and the task's reward; "other" is the rest of
``env.step`` (action checks, info, wrappers).

``--vs-fetch`` alternates ``--rounds`` rounds of this measurement with ``bench_fetch.py`` run
in the Gymnasium-Robotics venv (a subprocess, same environment and CPU affinity), and prints
both medians, their ratio (the figure) and the median of the per-round ratios (each round's
two runs are seconds apart, so that one is less exposed to a shared machine's load drifting).

Run on one core::

    LP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 MUJOCO_GL=egl taskset -c 0 \\
        python bench/bench_env.py [--repeats 7] [--vs-fetch [--rounds 3]]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
from common import (
    StageTimer,
    breakdown_table,
    machine_line,
    median_of,
    place_object_under_sweep,
    sweep_twists,
    warn_unless_one_core,
)

import ebvs_gym  # noqa: F401  (registers the ids)
from ebvs_gym.envs.config import AXES

ENV_ID = "ebvs_gym/EBVSPick-v0"
BENCH_DIR = Path(__file__).resolve().parent
ROBOTICS_PYTHON = BENCH_DIR.parent / ".venv-robotics" / "bin" / "python"


def sweep_env() -> tuple[gym.Env, np.ndarray]:
    """The env and the fixed sweep's actions (n, 5): vx, vy, vz, wz, suction (off)."""
    env = gym.make(ENV_ID, obs_mode="dict")
    action = env.unwrapped.config.action
    free = [AXES.index(axis) for axis in action.free_axes]
    twists = sweep_twists(env.unwrapped.config.control_period_s)
    actions = np.zeros((len(twists), len(free) + 1), np.float32)
    actions[:, :-1] = twists[:, free] / np.array(action.scales)
    return env, actions


def start_episode(env: gym.Env, actions: np.ndarray, sweeps: int) -> None:
    """Reset with seed 0, put the object under the sweep and run one untimed sweep.

    The warm-up sweep absorbs the GL context, numba dispatch and the placed object's first
    frame, so every measurement starts from the same state.

    Raises:
        SystemExit: the warm-up and ``sweeps`` timed sweeps would not fit in one episode.
    """
    limit = env.spec.max_episode_steps
    if (1 + sweeps) * len(actions) > limit:
        raise SystemExit(
            f"{1 + sweeps} sweeps of {len(actions)} steps exceed the episode's {limit} "
            "steps: use fewer --repeats or --breakdown-repeats"
        )
    env.reset(seed=0)
    place_object_under_sweep(env.unwrapped.scene)
    run_sweep(env, actions)


def run_sweep(env: gym.Env, actions: np.ndarray) -> int:
    """Step through the sweep; returns the events it produced.

    Raises:
        RuntimeError: the episode ended during the sweep (it must not).
    """
    n_events = 0
    for action in actions:
        _, _, terminated, truncated, info = env.step(action)
        n_events += info["n_events"]
        if terminated or truncated:
            raise RuntimeError(f"the episode ended during the sweep: {info}")
    return n_events


def steps_per_s(env: gym.Env, actions: np.ndarray, repeats: int) -> float:
    """Median env steps/s over ``repeats`` sweeps of a new episode."""
    start_episode(env, actions, repeats)
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        run_sweep(env, actions)
        rates.append(len(actions) / (time.perf_counter() - start))
    return median_of(rates)


def breakdown(env: gym.Env, actions: np.ndarray, repeats: int) -> str:
    """Per-stage cost over ``repeats`` sweeps of a new episode: a Markdown table, and the
    frames and events per step."""
    start_episode(env, actions, repeats)
    u = env.unwrapped
    timer = StageTimer()
    timer.wrap(u.scene, "step", "physics (Scene.step)")
    timer.wrap(u.sensor.renderer, "render", "rendering (FrameRenderer.render)")
    timer.wrap(u.sensor.simulator, "step", "event model (EventSimulator.step)")
    timer.wrap(u.perception, "process", "perception (EventPipeline.process)")
    timer.wrap(u, "_observation", "observation (EBVSEnv._observation)")
    timer.wrap(u.sensor, "plan", "frame planning (EventSensor.plan)")
    timer.wrap(u.scene.arm, "command_twist", "inner-loop command (ArmController.command_twist)")
    timer.wrap(u.task, "evaluate", "task and reward (Task.evaluate)")
    frames0 = u.sensor.frames_rendered
    n_events, total_s = 0, 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        n_events += run_sweep(env, actions)
        total_s += time.perf_counter() - start
    timer.restore()
    n_steps = repeats * len(actions)
    frames = (u.sensor.frames_rendered - frames0) / n_steps
    table = breakdown_table(dict(timer.seconds), total_s, n_steps)
    return f"{table}\n\n{frames:.2f} frames and {n_events / n_steps:.0f} events per step"


def fetch_steps_per_s(python: Path, steps: int, repeats: int) -> float:
    """Run bench_fetch.py in the Gymnasium-Robotics venv; its median steps/s.

    Raises:
        SystemExit: that venv is missing or the run failed.
    """
    if not python.exists():
        raise SystemExit(f"{python} not found: run `bash bench/setup_robotics_venv.sh` first")
    command = [str(python), str(BENCH_DIR / "bench_fetch.py"), "--json",
               "--steps", str(steps), "--repeats", str(repeats)]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"bench_fetch.py failed ({done.returncode}):\n{done.stderr}")
    return float(json.loads(done.stdout.strip().splitlines()[-1])["steps_per_s"])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=7, help="timed sweeps per measurement")
    parser.add_argument("--breakdown-repeats", type=int, default=3)
    parser.add_argument("--vs-fetch", action="store_true", help="alternate with bench_fetch.py")
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds (--vs-fetch)")
    parser.add_argument("--fetch-steps", type=int, default=500)
    parser.add_argument("--fetch-repeats", type=int, default=3)
    parser.add_argument("--robotics-python", type=Path, default=ROBOTICS_PYTHON)
    args = parser.parse_args(argv)
    warn_unless_one_core()
    print(machine_line())

    env, actions = sweep_env()
    what = f"{ENV_ID}, obs_mode dict, default config, fixed sweep of {len(actions)} steps"
    if args.vs_fetch:
        ours, theirs = [], []
        for i in range(args.rounds):
            ours.append(steps_per_s(env, actions, args.repeats))
            theirs.append(fetch_steps_per_s(args.robotics_python, args.fetch_steps,
                                            args.fetch_repeats))  # fmt: skip
            print(
                f"  round {i + 1}: ebvs {ours[-1]:7.1f} steps/s, fetch {theirs[-1]:7.1f} "
                f"steps/s, ratio {ours[-1] / theirs[-1]:.2f}"
            )
        rate, fetch = median_of(ours), median_of(theirs)
        paired = median_of([a / b for a, b in zip(ours, theirs, strict=True)])
    else:
        rate = steps_per_s(env, actions, args.repeats)
    table = breakdown(env, actions, args.breakdown_repeats)
    env.close()

    print(f"{what}: median of {args.repeats} sweeps")
    print(f"  steps/s {rate:10.1f}")
    print(f"\nbreakdown ({args.breakdown_repeats} sweeps, timers on):\n{table}")
    print("\nbench/RESULTS.md lines:")
    print(f"| env steps/s ({ENV_ID}, dict obs, fixed sweep, one core) | {rate:.0f} | >= 200 |")
    if args.vs_fetch:
        print(f"(median of the per-round ratios: {paired:.2f}x)")
        print(
            f"| steps/s vs FetchPickAndPlace-v4 rgb_array 240x180 ({args.rounds} alternating "
            f"rounds: {rate:.0f} vs {fetch:.1f}) | {rate / fetch:.2f}x | >= 2.5x |"
        )


if __name__ == "__main__":
    sys.exit(main())
