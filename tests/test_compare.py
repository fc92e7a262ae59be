"""ebvs-compare's table: one row per policy, task and shape, from episode results."""

import json
import math

from train.compare import markdown, policy_label, table_rows, training_steps
from train.evaluate import EpisodeResult


def result(shape, success, error_mm, n_switch=0):
    return EpisodeResult(shape, 0, success, error_mm, n_switch, n_switch, 100, 2.0, 1.0, "", 10)


def test_rows_give_success_errors_and_training_steps(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text(json.dumps({"env_steps": 123456}))
    spec = f"ppo:{run / 'best_model.zip'}"
    results = [result("triangle", True, 2.0), result("triangle", True, 4.0, n_switch=2),
               result("pentagon", False, math.nan), result("pentagon", True, math.nan)]  # fmt: skip
    rows = {r[2]: r for r in table_rows(spec, "ebvs_gym/EBVSPick-v0", results)}
    assert rows["triangle"][3:7] == ["2", "100%", "3.0", "4.0"]
    assert rows["pentagon"][4:7] == ["50%", "-", "-"]  # held nothing: no grasp error
    assert rows["all"][3:5] == ["4", "75%"] and rows["all"][8] == "2"
    assert rows["all"][9] == "123,456" and training_steps("ebvs") == "0 (scripted)"
    failed = table_rows(spec, "ebvs_gym/EBVSReach-v0", [result("triangle", False, math.nan)])
    assert failed[0][4:8] == ["0%", "-", "-", "-"]  # no success: no time to grasp either
    table = markdown(list(rows.values())).splitlines()
    assert table[0].startswith("| policy | task | shape") and len(table) == 2 + 3


def test_plot_labels_name_the_run():
    assert policy_label("ebvs") == "ebvs"
    assert policy_label("ppo:runs/ppo_reach_state/best_model.zip") == "ppo ppo_reach_state"
