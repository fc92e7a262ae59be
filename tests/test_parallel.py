"""Episodes past one process: local workers and Ray give the serial table to the digit, and a
worker that dies has its tasks run again, none lost or counted twice."""

import json
import os
import signal
import sys
import time
from dataclasses import asdict

import pytest
from ebvs_gym.train.evaluate import evaluate
from ebvs_gym.train.parallel import MAX_ATTEMPTS, WorkerLost, run_tasks

pytestmark = pytest.mark.xdist_group("ray")  # one Ray runtime on the 2 cores, not two


def crash_once(task: tuple[str, int]) -> int:
    """Kill this worker the first time task 1 runs (a marker file remembers), else x10."""
    marker, value = task
    if value == 1 and not os.path.exists(marker):
        open(marker, "w").close()
        os.kill(os.getpid(), signal.SIGKILL)
    time.sleep(0.1)
    return 10 * value


def inverse(x: float) -> float:
    return 1 / x


def always_crash(task: int) -> int:
    os.kill(os.getpid(), signal.SIGKILL)
    return task


def records(results) -> str:
    """The per-episode records as ebvs-eval writes them, wall time aside (NaN as NaN)."""
    return json.dumps([{k: v for k, v in asdict(r).items() if k != "wall_s"} for r in results])


@pytest.mark.parametrize("where", ["processes", "ray"])
def test_a_killed_worker_has_its_tasks_run_again_none_lost_or_twice(where, tmp_path, request):
    ray = "local" if where == "ray" else None
    if ray:  # Ray's workers cannot import this test module: send its functions by value
        request.getfixturevalue("ray_local").cloudpickle.register_pickle_by_value(
            sys.modules[__name__]
        )
    retried = []
    tasks = [(str(tmp_path / "crashed"), v) for v in range(5)]
    out = list(
        run_tasks(crash_once, tasks, workers=2, ray=ray, on_retry=lambda i, why: retried.append(i))
    )
    assert sorted(out) == [(i, 10 * i) for i in range(5)]
    assert any(1 in indices for indices in retried)
    with pytest.raises(WorkerLost, match=f"{MAX_ATTEMPTS} times"):
        list(run_tasks(always_crash, [0], workers=2, ray=ray))


def test_a_tasks_own_error_is_raised_as_it_is():
    with pytest.raises(ZeroDivisionError):
        list(run_tasks(inverse, [2, 0], workers=2))
    with pytest.raises(ValueError, match="workers"):
        list(run_tasks(abs, [1], workers=0))


def test_local_workers_and_ray_give_the_serial_records_to_the_digit(ray_local, tmp_path):
    args = ("ebvs", "ebvs_gym/EBVSReach-v1", ["triangle", "pentagon"], 2)
    kwargs = {"seed": 3, "progress": False, "max_episode_steps": 60}
    serial = evaluate(*args, **kwargs)
    local = evaluate(*args, **kwargs, workers=2, out=tmp_path / "local")
    on_ray = evaluate(*args, **kwargs, workers=2, ray="local")
    assert [(r.shape, r.seed) for r in on_ray] == [
        ("triangle", 3), ("triangle", 4), ("pentagon", 3), ("pentagon", 4)
    ]  # fmt: skip
    assert records(serial) == records(local) == records(on_ray)
    assert any(r.steps > 10 for r in serial)
    written = json.loads((tmp_path / "local" / "episodes.json").read_text())
    assert [(r["shape"], r["seed"]) for r in written] == [(r.shape, r.seed) for r in serial]


def test_no_cluster_at_the_address_is_one_clear_line(monkeypatch, capsys, tmp_path):
    """Ray raises ConnectionError where no cluster answers (``ray.init(address="auto")``
    with none running); ebvs-eval says so in one line, before touching its output. (Ray
    finds any runtime running on the machine, this session's too: so its answer is stood in.)"""
    import ray
    from ebvs_gym.train.evaluate import main

    def no_cluster(*args, **kwargs):
        raise ConnectionError("Could not find any running Ray instance.")

    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    monkeypatch.setattr(ray, "init", no_cluster)
    out = tmp_path / "out"
    args = ["--policy", "ebvs", "--episodes", "1", "--shape", "triangle", "--ray", "auto"]
    with pytest.raises(SystemExit) as exit_:
        main([*args, "--out", str(out)])
    assert exit_.value.code == 2
    assert "--ray auto: no Ray cluster found there" in capsys.readouterr().err
    assert not out.exists()


def test_workers_know_a_shape_registered_in_the_calling_process():
    """A fresh worker imports the package, not the caller's registrations: the task carries
    the shape's registry entry."""
    from ebvs_gym.sim.shapes import Shape, register_shape, unregister_shape

    register_shape(Shape("late_quad", ((1, 0), (0, 0.7), (-1, 0), (0, -0.7))))
    try:
        results = evaluate(
            "ebvs", "ebvs_gym/EBVSReach-v1", ["late_quad"], 2,
            progress=False, max_episode_steps=5, workers=2,
        )  # fmt: skip
    finally:
        unregister_shape("late_quad")
    assert [(r.shape, r.steps) for r in results] == [("late_quad", 5), ("late_quad", 5)]


_SLEEPER = """
import os, sys, time
from ebvs_gym.train.parallel import run_tasks

def sleep_and_tell(folder):
    open(os.path.join(folder, str(os.getpid())), "w").close()
    time.sleep(120)

if __name__ == "__main__":
    list(run_tasks(sleep_and_tell, [sys.argv[1]] * 2, workers=2))
"""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"  # a zombie has ended
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads process states from /proc")
def test_a_sigterm_to_the_caller_ends_its_workers_tasks(tmp_path):
    import subprocess

    script = tmp_path / "sleepers.py"
    script.write_text(_SLEEPER)
    folder = tmp_path / "pids"
    folder.mkdir()
    main = subprocess.Popen([sys.executable, str(script), str(folder)])
    deadline = time.monotonic() + 60
    while len(os.listdir(folder)) < 2 and time.monotonic() < deadline:
        time.sleep(0.1)
    workers = [int(name) for name in os.listdir(folder)]
    assert len(workers) == 2 and all(_alive(pid) for pid in workers)
    main.send_signal(signal.SIGTERM)
    assert main.wait(timeout=30) == 128 + signal.SIGTERM
    deadline = time.monotonic() + 10
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(pid) for pid in workers)  # not left sleeping out their task
