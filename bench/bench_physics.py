"""Physics throughput of the scene: raw substeps/s and inner-loop control steps/s.

Run on one core: ``LP_NUM_THREADS=1 taskset -c 0 python bench/bench_physics.py``. Prints the
median of several repeats of

- ``mj_step`` alone on the scene's model (MuJoCo's cost),
- ``Scene.step(1)`` (adds the inner loop and suction gating per substep; suction on),
- one control step, ``scene.arm.command_twist`` + ``step(10)`` (a 50 Hz env step at the 2 ms
  timestep).
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco
import numpy as np

from ebvs_gym.sim import Scene


def _median_rate(run, count: int, repeats: int) -> float:
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        run(count)
        rates.append(count / (time.perf_counter() - start))
    return statistics.median(rates)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--substeps", type=int, default=2000)
    args = parser.parse_args()

    scene = Scene()
    rng = np.random.default_rng(0)
    twists = rng.uniform(-1, 1, (256, 6)) * [0.05, 0.05, 0.03, 0.0, 0.0, 0.2]

    def raw(n: int) -> None:
        for _ in range(n):
            mujoco.mj_step(scene.model, scene.data)

    def substeps(n: int) -> None:
        scene.step(n)

    def control(n: int) -> None:
        for i in range(n):
            scene.arm.command_twist(twists[i % len(twists)])
            scene.step(10)

    scene.reset()
    raw_rate = _median_rate(raw, args.substeps, args.repeats)
    scene.reset()
    scene.gripper.set_suction(True)
    scene.arm.command_twist(twists[0])
    step_rate = _median_rate(substeps, args.substeps, args.repeats)
    scene.reset()
    control_rate = _median_rate(control, args.substeps // 10, args.repeats)
    print(f"mj_step               {raw_rate:10.0f} substeps/s")
    print(f"Scene.step(1)         {step_rate:10.0f} substeps/s")
    print(
        f"command_twist+step(10){control_rate:10.0f} control steps/s "
        f"({control_rate * 10 * scene.model.opt.timestep:.1f}x real time)"
    )


if __name__ == "__main__":
    main()
