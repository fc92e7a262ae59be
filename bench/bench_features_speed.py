"""Benchmark: the features env's speed, under the scripted expert and under a learner.

Figure (issue 23, part 3): env steps per wall second of ``ebvs_gym/EBVSPick-v1`` with
``obs_mode="features"`` on one core, at the same events per step: the scripted expert's
episodes (``EBVSPolicy``, which sees the object and makes the event camera render) and a new
learner's (uniform random actions: the object mostly out of view). Each run is one process:
``--steps`` steps from seed 0 (an ended episode resets with the next seed), the env's time
only (not the actor's), after 20 untimed steps of each actor (GL context, numba dispatch);
a first run per checkout, not counted, fills numba's cache (a new checkout compiles the
kernels its episodes reach).
Both clocks are printed: wall time, and the process's CPU time, which a machine shared with
other jobs inflates far less (the figure per core is steps per CPU second).

``--versus-checkout PATH`` measures this checkout and the one at PATH (say, a worktree of
main) alternately, ``--rounds`` times, each run a fresh process importing the package from
its checkout, and prints both medians and their ratio: the before/after of a code change in
one run. ``--breakdown`` adds each stage's share of a step (timers wrapped around the stages'
methods, this checkout)::

    LP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 MUJOCO_GL=egl taskset -c 0 \\
        python bench/bench_features_speed.py [--steps 250] [--rounds 3] \\
        [--versus-checkout ../main] [--breakdown]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from common import (
    THIS_CHECKOUT,
    StageTimer,
    breakdown_table,
    import_from_checkout,
    machine_line,
    median_of,
    run_in_checkout,
    warn_unless_one_core,
)

import_from_checkout()

# isort: split
import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from ebvs_gym.policies import EBVSPolicy  # noqa: E402

import ebvs_gym  # noqa: E402, F401  (registers the ids)

ENV_ID = "ebvs_gym/EBVSPick-v1"
ACTORS = ("expert", "random")
CLOCKS = ("steps_per_cpu_s", "steps_per_s")


def run_actor(env: gym.Env, actor: str, steps: int) -> dict[str, float]:
    """``steps`` steps of ``actor`` from seed 0: the env's wall and CPU seconds, its events
    and frames."""
    policy = EBVSPolicy.from_env(env) if actor == "expert" else None
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    start, wall_s, cpu_s, events, frames = True, 0.0, 0.0, 0, 0
    for i in range(steps):
        if policy is not None:
            action, _ = policy.predict(obs, episode_start=np.array([start]), deterministic=True)
        else:
            action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        wall, cpu = time.perf_counter(), time.process_time()
        obs, _, terminated, truncated, info = env.step(action)
        wall_s += time.perf_counter() - wall
        cpu_s += time.process_time() - cpu
        events += info["n_events"]
        start = terminated or truncated
        if start:
            frames += info["frames_rendered"]
            obs, _ = env.reset(seed=i + 1)
    frames += 0 if start else info["frames_rendered"]
    return {"wall_s": wall_s, "cpu_s": cpu_s, "events": events, "frames": frames}


def rates(steps: int) -> dict[str, dict[str, float]]:
    """Per actor: env steps per wall and per CPU second, events and frames per step."""
    env = gym.make(ENV_ID, obs_mode="features")
    for actor in ACTORS:  # warm-up: GL context, numba dispatch
        run_actor(env, actor, 20)
    out = {}
    for actor in ACTORS:
        r = run_actor(env, actor, steps)
        out[actor] = {
            "steps_per_s": steps / r["wall_s"],
            "steps_per_cpu_s": steps / r["cpu_s"],
            "events_per_step": r["events"] / steps,
            "frames_per_step": r["frames"] / steps,
        }
    env.close()
    return out


def breakdown(actor: str, steps: int) -> str:
    """Each stage's ms per step and share of the env's time over ``steps`` steps of ``actor``:
    a Markdown table, and the frames and events per step."""
    env = gym.make(ENV_ID, obs_mode="features")
    u, p = env.unwrapped, env.unwrapped.perception
    stages = [
        (u.scene, "step", "physics and inner loop (Scene.step)"),
        (u.sensor.renderer, "render", "render and pixel read (FrameRenderer.render)"),
        (u.sensor, "_object_box", "object's image box (EventSensor._object_box)"),
        (u.sensor, "_table_fills_view", "table in view (EventSensor._table_fills_view)"),
        (u.sensor, "plan", "frame planning (EventSensor.plan)"),
        (u.sensor.simulator, "step", "DVS model (EventSimulator.step)"),
        (p.noise_filter, "apply", "noise filter"),
        (p.detector, "detect", "eHarris (EHarrisDetector.detect)"),
        (p.heatmap, "add", "heat-map splats"),
        (p.heatmap, "shift", "heat-map shifts"),
        (p.heatmap, "peaks", "heat-map peaks"),
        (p, "_pending_affine", "motion flow (EventPipeline._pending_affine)"),
        (u, "_update_memory", "goal estimate and search (EBVSEnv._update_memory)"),
        (u, "_observation", "observation (EBVSEnv._observation)"),
        (u.task, "evaluate", "task and reward (Task.evaluate)"),
    ]
    run_actor(env, actor, 20)
    timer = StageTimer()
    for obj, method, stage in stages:
        timer.wrap(obj, method, stage)
    r = run_actor(env, actor, steps)
    timer.restore()
    env.close()
    table = breakdown_table(dict(timer.seconds), r["wall_s"], steps)
    return (
        f"{table}\n\n{r['frames'] / steps:.2f} frames and {r['events'] / steps:.0f} events per step"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=250, help="steps per actor and run")
    parser.add_argument("--rounds", type=int, default=3, help="runs per checkout")
    parser.add_argument("--versus-checkout", type=Path, default=None, metavar="PATH")
    parser.add_argument("--breakdown", action="store_true", help="add each stage's share")
    parser.add_argument("--json", action="store_true", help="one run, as a JSON line")
    args = parser.parse_args(argv)
    if args.json:
        print(json.dumps(rates(args.steps)))
        return
    warn_unless_one_core()
    print(machine_line())
    checkouts = {"this checkout": THIS_CHECKOUT}
    if args.versus_checkout is not None:
        checkouts["versus"] = args.versus_checkout.resolve()
    runs: dict[str, list[dict]] = {name: [] for name in checkouts}
    for root in checkouts.values():  # numba's cache, compiled in a new checkout: not timed
        run_in_checkout(root, Path(__file__), ["--json", "--steps", str(args.steps)])
    for _ in range(args.rounds):
        for name, root in checkouts.items():
            out = run_in_checkout(root, Path(__file__), ["--json", "--steps", str(args.steps)])
            runs[name].append(json.loads(out.strip().splitlines()[-1]))
    print(f"{ENV_ID}, features, {args.steps} steps per actor, median of {args.rounds} runs:")
    medians = {
        name: {(a, k): median_of([r[a][k] for r in results]) for a in ACTORS for k in CLOCKS}
        for name, results in runs.items()
    }
    for name, results in runs.items():
        for actor in ACTORS:
            per_run = " ".join(f"{r[actor]['steps_per_cpu_s']:.1f}" for r in results)
            last = results[-1][actor]
            print(
                f"  {name} ({checkouts[name]}), {actor}: "
                f"{medians[name][actor, 'steps_per_cpu_s']:.1f} env steps per CPU s (runs: "
                f"{per_run}), {medians[name][actor, 'steps_per_s']:.1f} per wall s; "
                f"{last['events_per_step']:.0f} events and {last['frames_per_step']:.2f} "
                "frames per step"
            )
    if "versus" in medians:
        for actor in ACTORS:
            cpu, wall = (
                medians["this checkout"][actor, k] / medians["versus"][actor, k] for k in CLOCKS
            )
            print(f"  ratio (this checkout / versus), {actor}: {cpu:.2f} CPU, {wall:.2f} wall")
    if args.breakdown:
        for actor in ACTORS:
            print(f"\nbreakdown, {actor} ({args.steps} steps, timers on):\n")
            print(breakdown(actor, args.steps))


if __name__ == "__main__":
    main()
