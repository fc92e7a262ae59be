"""Benchmark: evaluation episodes per second in this process, on local workers and on Ray.

The same seeded episodes of the scripted controller (``ebvs-eval``'s `evaluate`, the records
checked equal) run serially, on ``--workers`` local processes and as Ray tasks on a local
runtime of as many CPUs; each figure includes its workers' start-up (processes, GL contexts,
the policy), as a user's command pays it. Ray's own overhead per task is measured apart, as
the median round trip of an empty task. Prints episodes per second and what a cluster of
``--cluster-cpus`` would take for ``--table`` episodes at this machine's per-episode cost::

    MUJOCO_GL=egl LP_NUM_THREADS=1 OMP_NUM_THREADS=1 python bench/bench_parallel_eval.py \\
        [--episodes 4] [--workers 2] [--env ebvs_gym/EBVSPick-v0]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from dataclasses import asdict

import ebvs_gym  # noqa: F401  (sets MUJOCO_GL=egl when unset, before mujoco is imported)

# isort: split
from common import machine_line
from ebvs_gym.train.evaluate import evaluate
from ebvs_gym.train.parallel import init_ray


def noop(x: int) -> int:
    return x


def ray_overhead_ms(tasks: int = 200) -> float:
    """Median round trip (ms) of an empty Ray task, submitted and awaited one at a time."""
    import ray

    remote = ray.remote(num_cpus=1)(noop)
    ray.get(remote.remote(0))  # a worker up
    times = []
    for i in range(tasks):
        start = time.perf_counter()
        ray.get(remote.remote(i))
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="ebvs_gym/EBVSPick-v0", help="the speed table's task")
    parser.add_argument("--episodes", type=int, default=4, help="episodes per shape (3 shapes)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--table", type=int, default=1000, help="episodes of the table on paper")
    parser.add_argument("--cluster-cpus", type=int, default=64)
    args = parser.parse_args()
    print(machine_line())
    shapes = ["triangle", "rectangle", "pentagon"]
    n = len(shapes) * args.episodes
    runs = {
        "serial": {},
        f"{args.workers} local workers": {"workers": args.workers},
        f"Ray, local runtime of {args.workers} CPUs": {"workers": args.workers, "ray": "local"},
    }
    reference, rates = None, {}
    for label, kwargs in runs.items():
        if "ray" in kwargs:
            init_ray("local", args.workers)
        start = time.perf_counter()
        results = evaluate("ebvs", args.env, shapes, args.episodes, progress=False, **kwargs)
        wall = time.perf_counter() - start
        records = json.dumps(
            [{k: v for k, v in asdict(r).items() if k != "wall_s"} for r in results]
        )
        same = reference is None or records == reference
        reference = reference or records
        rates[label] = n / wall
        per_episode = statistics.median(r.wall_s for r in results)
        print(
            f"  {label}: {n} episodes in {wall:.1f} s, {n / wall:.2f} episodes/s "
            f"(median {per_episode:.2f} s an episode inside a worker; records "
            f"{'equal to the serial ones' if same else 'DIFFER'})"
        )
    overhead = ray_overhead_ms()
    episode_s = 1 / rates["serial"]
    table_min = args.table * episode_s / 60
    print(f"  Ray's own overhead: {overhead:.2f} ms per task (median round trip, empty task)")
    print(
        f"  on paper: {args.table} episodes on {args.cluster_cpus} CPUs at this machine's "
        f"{episode_s:.2f} s an episode: {table_min / args.cluster_cpus:.1f} min "
        f"(serial here: {table_min:.0f} min)"
    )


if __name__ == "__main__":
    main()
