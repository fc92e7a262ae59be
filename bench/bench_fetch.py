"""Reference figure: Gymnasium-Robotics' FetchPickAndPlace-v4 rendering every step, steps/s.

The yardstick of the target "at least 2.5x the steps/s of FetchPickAndPlace rendering an
rgb_array at 240 x 180 on one core": ``gym.make("FetchPickAndPlace-v4",
render_mode="rgb_array", width=240, height=180)``, uniform random actions (seeded), and a
``render()`` after every ``step()``. Only step + render is timed; the reset at the end of each
50-step episode is not (ebvs-gym's bench times no reset either). One untimed episode first,
then ``--repeats`` timed runs of ``--steps`` steps; the median is printed.

Gymnasium-Robotics needs mujoco 3.3.0 (it fails with 3.17 and 4.x), so this runs in its own
venv, made by ``bench/setup_robotics_venv.sh``::

    bash bench/setup_robotics_venv.sh
    LP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 MUJOCO_GL=egl taskset -c 0 \\
        .venv-robotics/bin/python bench/bench_fetch.py [--steps 500] [--repeats 5] [--json]

``bench_env.py --vs-fetch`` runs it alternately with its own measurement and prints the ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")  # read when mujoco is first imported

# isort: split
import gymnasium as gym
import numpy as np
from common import machine_line, median_of, warn_unless_one_core

ENV_ID = "FetchPickAndPlace-v4"
WIDTH, HEIGHT = 240, 180


def make_env() -> gym.Env:
    """FetchPickAndPlace-v4 rendering rgb_array frames of 240 x 180.

    Raises:
        SystemExit: gymnasium_robotics is missing (run bench/setup_robotics_venv.sh).
    """
    try:
        import gymnasium_robotics
    except ImportError:
        raise SystemExit(
            "gymnasium_robotics is not installed in this Python; run "
            "`bash bench/setup_robotics_venv.sh` and use .venv-robotics/bin/python"
        ) from None
    gym.register_envs(gymnasium_robotics)  # the Fetch ids exist only after this
    return gym.make(ENV_ID, render_mode="rgb_array", width=WIDTH, height=HEIGHT)


def run(env: gym.Env, actions: np.ndarray) -> float:
    """Step and render through ``actions``, resetting (untimed) at episode ends; wall s."""
    busy_s = 0.0
    for action in actions:
        start = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        frame = env.render()
        busy_s += time.perf_counter() - start
        if terminated or truncated:
            env.reset()
    if frame.shape != (HEIGHT, WIDTH, 3):
        raise RuntimeError(f"render() gave shape {frame.shape}, expected {(HEIGHT, WIDTH, 3)}")
    return busy_s


def measure(steps: int, repeats: int, seed: int = 0) -> float:
    """Median steps/s (step + render) over ``repeats`` runs of ``steps`` random actions."""
    env = make_env()
    env.reset(seed=seed)
    env.action_space.seed(seed)
    sample = env.action_space.sample
    run(env, np.array([sample() for _ in range(50)]))  # warm-up: GL context, first episode
    rates = []
    for _ in range(repeats):
        actions = np.array([sample() for _ in range(steps)])
        rates.append(steps / run(env, actions))
    env.close()
    return median_of(rates)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", action="store_true", help="print one JSON line only")
    args = parser.parse_args(argv)
    rate = measure(args.steps, args.repeats)
    if args.json:
        print(json.dumps({"env": ENV_ID, "steps_per_s": rate}))
        return
    warn_unless_one_core()
    import mujoco

    print(machine_line())
    print(
        f"{ENV_ID}, rgb_array {WIDTH}x{HEIGHT} every step, random actions, mujoco "
        f"{mujoco.__version__}, gymnasium {gym.__version__}: median of {args.repeats} x "
        f"{args.steps} steps"
    )
    print(f"  steps/s {rate:10.1f}")


if __name__ == "__main__":
    main()
