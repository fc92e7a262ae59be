"""Learners on pick and place (issue 24): the shipped configs train, save, reload and are
evaluated by ebvs-eval; ebvs-compare's place columns from known episode records."""

import json
import math
from pathlib import Path

import pytest
from ebvs_gym.train import evaluate
from ebvs_gym.train.compare import PLACE_COLUMNS, markdown, table_rows, training
from ebvs_gym.train.config import load_train_config
from ebvs_gym.train.records import EpisodeResult
from ebvs_gym.train.train import train

PLACE = "ebvs_gym/EBVSPickAndPlace-v1"
CONFIGS = Path(__file__).parents[1] / "configs" / "train"
FAST = ["max_episode_steps=24", "n_envs=1", "vec_env=dummy", "checkpoint_freq_steps=100",
        "eval.freq_steps=100", "eval.episodes=1"]  # fmt: skip
SHORT = {  # a few hundred steps of each (cloning: two epochs on one short demonstration)
    "bc_place_v1_features": ["pretrain.epochs=2"],
    "sac_her_place_v1_state": ["total_steps=300", "algo_kwargs.learning_starts=100",
                               "algo_kwargs.buffer_size=1000", "budget_minutes=null"],
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(SHORT))
def test_place_config_trains_saves_reloads_and_is_evaluated_by_ebvs_eval(name, tmp_path, capsys):
    from ebvs_gym.train.record import record

    overrides = [*FAST, *SHORT[name], f"runs_dir={tmp_path}"]
    cfg = load_train_config(CONFIGS / f"{name}.yaml")
    if cfg.pretrain is not None:  # one short expert episode to clone
        record("ebvs", PLACE, 1, cfg.obs_mode, "ebvs/test-place-v0", max_episode_steps=24,
               data_path=tmp_path / "data", progress=False)  # fmt: skip
        overrides += ["pretrain.dataset=ebvs/test-place-v0", f"pretrain.data_path={tmp_path}/data"]
    cfg = load_train_config(CONFIGS / f"{name}.yaml", overrides)
    model = train(cfg, progress=False)
    assert cfg.env_id == PLACE and model.num_timesteps >= cfg.total_steps
    spec = f"{cfg.algo}:{cfg.run_dir / 'best_model.zip'}"
    assert training(spec)[0] == f"{model.num_timesteps:,}"  # ebvs-compare's train steps
    out = tmp_path / "eval"
    argv = ["--policy", spec, "--env", PLACE, "--episodes", "1", "--shape", "triangle",
            "--max-episode-steps", "5", "--out", str(out), "--workers", "1"]  # fmt: skip
    capsys.readouterr()  # training's own output
    assert evaluate.main(argv) == 0
    assert "| mean e_place (mm) |" in capsys.readouterr().out.splitlines()[0]
    (record_,) = json.loads((out / "episodes.json").read_text())
    assert record_["steps"] == 5 and not record_["success"]
    assert math.isnan(record_["place_error_mm"])  # nothing released in 0.5 s


def episode(shape: str, success: bool, grasp_mm: float, place_mm: float | None, time_s: float):
    """An episode record: ``place_mm`` None where the task does not place, NaN where nothing
    was released."""
    return EpisodeResult(shape, 0, success, grasp_mm, 1, 1, 100, time_s, 1.0, "", 10,
                         place_error_mm=place_mm)  # fmt: skip


def test_compare_shows_the_place_errors_and_the_time_to_place(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text(json.dumps({"env_steps": 0, "wall_s": 420.0}))
    spec = f"ppo:{run / 'best_model.zip'}"
    results = [
        episode("triangle", True, 2.0, 3.0, 20.0),
        episode("triangle", True, 4.0, 6.0, 30.0),
        # Released 45 mm off the target, then out of time: its place error counts (an object
        # set down off the target is a placement), its grasp error and time do not.
        episode("triangle", False, 50.0, 45.0, 50.0),
        episode("pentagon", False, 7.0, math.nan, 50.0),  # held, never released
    ]
    rows = {r[2]: r for r in table_rows(spec, PLACE, results, place=True)}
    by_column = {shape: dict(zip(PLACE_COLUMNS, row, strict=True)) for shape, row in rows.items()}
    triangle, pentagon, overall = by_column["triangle"], by_column["pentagon"], by_column["all"]
    assert [triangle[c] for c in PLACE_COLUMNS[3:10]] == ["3", "67%", "3.0", "4.0", "18.0",
                                                          "45.0", "25.0"]  # fmt: skip
    assert [pentagon[c] for c in PLACE_COLUMNS[4:10]] == ["0%", "-", "-", "-", "-", "-"]
    assert [overall[c] for c in PLACE_COLUMNS[3:10]] == ["4", "50%", "3.0", "4.0", "18.0",
                                                         "45.0", "25.0"]  # fmt: skip
    assert overall["train steps"] == "0" and overall["train wall (min)"] == "7.0"
    # Another task in the same comparison: '-' under the place columns, its time to grasp.
    pick = table_rows("ebvs", "ebvs_gym/EBVSPick-v1", [episode("rectangle", True, 1.0, None, 15.0)],
                      place=True)[0]  # fmt: skip
    assert pick[5:10] == ["1.0", "1.0", "-", "-", "15.0"] and len(pick) == len(PLACE_COLUMNS)
    table = markdown([*rows.values(), pick], place=True).splitlines()
    assert table[0] == "| " + " | ".join(PLACE_COLUMNS) + " |" and len(table) == 2 + 4
