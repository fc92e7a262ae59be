"""ebvs-sweep: runs over seeds and grid values, gathered into one table and one PNG."""

import json
from pathlib import Path

import pytest
from ebvs_gym.train.sweep import main, parse_seeds, trials

from ebvs_gym.config import ConfigError

CONFIG = Path(__file__).parents[1] / "configs" / "train" / "ppo_reach_v1_state.yaml"


def test_seeds_and_grid_expand_into_every_combination():
    assert parse_seeds("0-2") == [0, 1, 2] and parse_seeds("3,7") == [3, 7]
    runs = trials("x", [0, 1], ["algo_kwargs.gamma=0.9,0.99"])
    assert [r.name for r in runs] == [
        "x-seed0-algo_kwargs.gamma=0.9",
        "x-seed1-algo_kwargs.gamma=0.9",
        "x-seed0-algo_kwargs.gamma=0.99",
        "x-seed1-algo_kwargs.gamma=0.99",
    ]
    assert runs[1].overrides == ("algo_kwargs.gamma=0.9", "seed=1", f"name={runs[1].name}")
    assert len({r.group for r in runs}) == 2
    with pytest.raises(ConfigError, match="--seeds"):
        parse_seeds("a-b")
    with pytest.raises(ConfigError, match="key=value"):
        trials("x", [0], ["gamma"])


def test_a_two_seed_sweep_trains_both_and_gathers_them(tmp_path, capsys):
    fast = ["total_steps=64", "max_episode_steps=16", "n_envs=1", "algo_kwargs.n_steps=32",
            "algo_kwargs.batch_size=32", "algo_kwargs.n_epochs=1", "eval.episodes=1",
            "eval.freq_steps=32", "checkpoint_freq_steps=32", f"runs_dir={tmp_path}"]  # fmt: skip
    assert main([str(CONFIG), "--seeds", "0-1", "--workers", "2", "--set", *fast]) == 0
    for seed in (0, 1):
        assert (tmp_path / f"ppo_reach_v1_state-seed{seed}" / "best_model.zip").exists()
        assert (tmp_path / f"ppo_reach_v1_state-seed{seed}.log").exists()
    summary = json.loads((tmp_path / "ppo_reach_v1_state-sweep" / "summary.json").read_text())
    (row,) = summary.values()
    assert row["seeds"] == [0, 1] and row["env_steps"] == 64
    assert (tmp_path / "ppo_reach_v1_state-sweep" / "curves.png").exists()
    assert "± " in capsys.readouterr().out


def test_a_sweep_whose_run_fails_names_it_and_exits_non_zero(tmp_path, capsys):
    fast = ["total_steps=64", "max_episode_steps=16", "n_envs=1", f"runs_dir={tmp_path}",
            "algo_kwargs.no_such_argument=1"]  # fmt: skip
    assert main([str(CONFIG), "--seeds", "0", "--set", *fast]) == 1
    assert "ppo_reach_v1_state-seed0 failed: see" in capsys.readouterr().err
    log = (tmp_path / "ppo_reach_v1_state-seed0.log").read_text()
    assert "no_such_argument" in log


def test_an_evaluations_file_read_half_written_waits_for_the_next_poll(tmp_path):
    """SB3 rewrites evaluations.npz in place: a Tune trial polling it mid-write reads it again
    later; read after its run ended, a broken file is an error."""
    import zipfile

    from ebvs_gym.train.sweep import _curve

    _fake_run(tmp_path / "run", [0, 1000], [0.25, 0.75])
    log = tmp_path / "run" / "eval" / "evaluations.npz"
    steps, success = _curve(tmp_path / "run", written=True)
    assert steps.tolist() == [0, 1000] and success.tolist() == [0.25, 0.75]
    whole = log.read_bytes()
    for size in (0, 30, len(whole) // 2, len(whole) - 1):
        log.write_bytes(whole[:size])
        assert _curve(tmp_path / "run", written=True) is None, size
        with pytest.raises((EOFError, OSError, ValueError, zipfile.BadZipFile)):
            _curve(tmp_path / "run")


FAST = ["total_steps=64", "max_episode_steps=16", "n_envs=1", "algo_kwargs.n_steps=32",
        "algo_kwargs.batch_size=32", "algo_kwargs.n_epochs=1", "eval.episodes=1",
        "eval.freq_steps=32", "checkpoint_freq_steps=32"]  # fmt: skip


@pytest.mark.xdist_group("ray")  # one Ray runtime on the 2 cores, not two
def test_a_two_trial_sweep_on_ray_tune_trains_checkpoints_and_reports(tmp_path, ray_local):
    from ebvs_gym.train.sweep import tune_trial
    from ray import tune

    args = [str(CONFIG), "--seeds", "0-1", "--ray", "--set", *FAST, f"runs_dir={tmp_path}"]
    assert main(args) == 0
    sweep = tmp_path / "ppo_reach_v1_state-sweep"
    results = tune.Tuner.restore(str(sweep / "tune"), tune_trial).get_results()
    assert len(results) == 2 and not results.errors
    for result in results:
        assert result.metrics["env_steps"] == 64 and 0.0 <= result.metrics["success"] <= 1.0
        run = json.loads((Path(result.checkpoint.path) / "run.json").read_text())
        assert run["env_steps"] == 64 and (Path(run["run_dir"]) / "best_model.zip").exists()
    (row,) = json.loads((sweep / "summary.json").read_text()).values()
    assert row["seeds"] == [0, 1] and row["env_steps"] == 64


@pytest.mark.xdist_group("ray")
def test_an_interrupted_tune_sweep_resumes_its_trials_from_their_checkpoints(tmp_path, ray_local):
    """Interrupted (SIGINT, as Ctrl-C), the sweep saves Tune's state; --resume restores it
    and the unfinished trial goes on from its run's last checkpoint."""
    import signal
    import subprocess
    import sys
    import time

    args = [str(CONFIG), "--seeds", "0", "--ray", "--set", *FAST, "total_steps=3000",
            f"runs_dir={tmp_path}"]  # fmt: skip
    args.remove("total_steps=64")
    tune_dir = tmp_path / "ppo_reach_v1_state-sweep" / "tune"
    first = subprocess.Popen([sys.executable, "-m", "ebvs_gym.train.sweep", *args])
    deadline = time.monotonic() + 240
    while len(list(tune_dir.glob("tune_trial_*/checkpoint_*"))) < 2:  # reported to Tune
        assert time.monotonic() < deadline and first.poll() is None, "no checkpoint in time"
        time.sleep(0.5)
    first.send_signal(signal.SIGINT)
    assert first.wait(timeout=120) == 0
    assert main([*args, "--resume"]) == 0
    log = (tmp_path / "ppo_reach_v1_state-seed0.log").read_text()
    assert "resuming" in log and "(0 env steps)" not in log
    (row,) = json.loads(
        (tmp_path / "ppo_reach_v1_state-sweep" / "summary.json").read_text()
    ).values()
    assert row["env_steps"] >= 3000


def _fake_run(run_dir: Path, steps: list[int], successes: list[float], rounds=None) -> None:
    """A run folder as ebvs-train leaves it: its evaluations and, if cloned, its rounds."""
    import numpy as np

    (run_dir / "eval").mkdir(parents=True)
    np.savez(
        run_dir / "eval" / "evaluations.npz",
        timesteps=np.array(steps),
        successes=np.array([[s] for s in successes]),
    )
    if rounds is not None:
        (run_dir / "pretrain").mkdir()
        summary = {"rounds": [{"round": i + 1, "success_rate": r} for i, r in enumerate(rounds)]}
        (run_dir / "pretrain" / "summary.json").write_text(json.dumps(summary))


def test_imitation_runs_are_plotted_over_their_cloning_rounds(tmp_path):
    import numpy as np
    from ebvs_gym.train.sweep import _rounds_curve, plot_curves

    _fake_run(tmp_path / "bc-seed0", [0], [0.9], rounds=[0.2, 0.6, 0.8])
    _fake_run(tmp_path / "ppo-seed0", [0, 1000, 2000], [0.0, 0.5, 1.0])
    x, y = _rounds_curve(tmp_path / "bc-seed0")
    np.testing.assert_array_equal(x, [0, 1, 2, 3])
    np.testing.assert_allclose(y, [0.2, 0.6, 0.8, 0.9])  # DAgger's rollouts, then the final
    assert _rounds_curve(tmp_path / "ppo-seed0") is None  # RL: over its env steps
    groups = {"bc": trials("bc", [0], []), "ppo": trials("ppo", [0], [])}
    plot_curves(tmp_path, {"bc": groups["bc"]}, tmp_path / "bc.png")
    plot_curves(tmp_path, groups, tmp_path / "both.png")
    assert (tmp_path / "bc.png").stat().st_size > 0 and (tmp_path / "both.png").stat().st_size > 0


def test_cloning_alone_is_plotted_over_its_epochs(tmp_path, monkeypatch):
    """Runs with no DAgger round have one evaluation each: their validation action error per
    epoch (pretrain.csv) is the curve."""
    import numpy as np
    from ebvs_gym.train import sweep

    for seed, errors in enumerate(([0.3, 0.02, 0.011], [0.3, 0.03, 0.012])):
        _fake_run(tmp_path / f"bc-seed{seed}", [0], [0.8], rounds=[])
        rows = "".join(f"0,{e},1.0,1.0,{m}\n" for e, m in enumerate(errors))
        header = "round,epoch,train_loss,val_loss,val_action_mse\n"
        (tmp_path / f"bc-seed{seed}" / "pretrain" / "pretrain.csv").write_text(header + rows)
    epochs, errors = sweep._cloning_curve(tmp_path / "bc-seed1")
    np.testing.assert_array_equal(epochs, [0, 1, 2])
    np.testing.assert_allclose(errors, [0.3, 0.03, 0.012])
    assert sweep._cloning_curve(tmp_path / "none") is None
    read = []
    monkeypatch.setattr(sweep, "_cloning_curve", lambda d: read.append(d.name) or (epochs, errors))
    sweep.plot_curves(tmp_path, {"bc": trials("bc", [0, 1], [])}, tmp_path / "bc.png")
    assert read == ["bc-seed0", "bc-seed1"] and (tmp_path / "bc.png").stat().st_size > 0
    read.clear()  # with a DAgger round, the rounds are the curve
    _fake_run(tmp_path / "dagger-seed0", [0], [0.9], rounds=[0.5])
    sweep.plot_curves(tmp_path, {"d": trials("dagger", [0], [])}, tmp_path / "d.png")
    assert read == []
