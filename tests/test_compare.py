"""ebvs-compare's table: one row per policy, task and shape, from episode results."""

import json
import math

import pytest
from ebvs_gym.train import compare
from ebvs_gym.train.cli import EvaluationError
from ebvs_gym.train.compare import markdown, policy_label, table_rows, training
from ebvs_gym.train.records import EpisodeResult

import ebvs_gym

REACH_V1 = ebvs_gym.ENV_IDS[3]
# The script on one short episode of Reach-v1 (an override may follow: argparse takes the last).
SHORT = ["--policy", "ebvs", "--env", REACH_V1, "--shape", "triangle", "--episodes", "1",
         "--max-episode-steps", "2"]  # fmt: skip


def result(shape, success, error_mm, n_switch=0):
    return EpisodeResult(shape, 0, success, error_mm, n_switch, n_switch, 100, 2.0, 1.0, "", 10)


def test_rows_give_success_errors_and_training_steps(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text(json.dumps({"env_steps": 123456, "wall_s": 90.0}))
    spec = f"ppo:{run / 'best_model.zip'}"
    results = [result("triangle", True, 2.0), result("triangle", True, 4.0, n_switch=2),
               result("pentagon", False, math.nan), result("pentagon", True, math.nan)]  # fmt: skip
    rows = {r[2]: r for r in table_rows(spec, "ebvs_gym/EBVSPick-v0", results)}
    assert rows["triangle"][3:7] == ["2", "100%", "3.0", "4.0"]
    assert rows["pentagon"][4:7] == ["50%", "-", "-"]  # held nothing: no grasp error
    assert rows["all"][3:5] == ["4", "75%"] and rows["all"][8] == "2"
    assert rows["all"][9:11] == ["123,456", "1.5"] and training("ebvs") == ("0 (scripted)", "-")
    failed = table_rows(spec, "ebvs_gym/EBVSReach-v0", [result("triangle", False, math.nan)])
    assert failed[0][4:8] == ["0%", "-", "-", "-"]  # no success: no time to grasp either
    table = markdown(list(rows.values())).splitlines()
    assert table[0].startswith("| policy | task | shape") and len(table) == 2 + 3
    (run / "summary.json").write_text(json.dumps({"epochs": 40}))  # a cloning summary
    with pytest.raises(EvaluationError, match="not a run's summary"):
        training(spec)


def test_plot_labels_name_the_run():
    assert policy_label("ebvs") == "ebvs"
    assert policy_label("ebvs:configs/policy/exact_pixels.yaml") == "ebvs exact_pixels"
    assert policy_label("ppo:runs/ppo_reach_state/best_model.zip") == "ppo ppo_reach_state"


def one_line_error(capsys, argv: list[str]) -> str:
    """ebvs-compare's stderr for ``argv``, checked to be one line with exit status 2."""
    with pytest.raises(SystemExit) as exit_info:
        compare.main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("ebvs-compare: error: "), err
    return err


ERRORS = [  # (arguments over SHORT, what stderr says); {tmp}: the test's folder
    (["--policy", "ppo"], "--policy 'ppo' must be 'ebvs', 'ebvs:POLICY.yaml', 'ALGO:PATH'"),
    (["--policy", "ppo:{tmp}/missing.zip"], "no trained model at {tmp}/missing.zip"),
    (["--config", "nonsense"], "neither a YAML file nor a preset; presets: clutter, dim"),
    (["--episodes", "0"], "argument --episodes: must be at least 1 (an integer), got '0'"),
    (["--env", "ebvs_gym/EBVSFly-v0"], "argument --env: invalid choice: 'ebvs_gym/EBVSFly-v0'"),
    (["--out", "{tmp}/past"], "--out {tmp}/past is not empty (a folder holds one run): pass --"),
    (["--out", "{tmp}", "--overwrite"], "--out {tmp} holds no compare.md, so no past run"),
]


@pytest.mark.parametrize(("extra", "says"), ERRORS, ids=[" ".join(e[0]) for e in ERRORS])
def test_user_errors_are_one_line_before_any_episode(tmp_path, capsys, extra, says):
    """A bad second --policy fails before the first one's episodes, and nothing is written."""
    (tmp_path / "notes.txt").write_text("not a comparison\n")
    (tmp_path / "past").mkdir()
    (tmp_path / "past" / "compare.md").write_text("| policy |\n")
    before = sorted(tmp_path.rglob("*"))
    argv = [*SHORT, "--out", str(tmp_path / "out"), *(a.format(tmp=tmp_path) for a in extra)]
    assert says.format(tmp=tmp_path) in one_line_error(capsys, argv)
    assert sorted(tmp_path.rglob("*")) == before


def test_a_comparison_folder_holds_one_comparison(tmp_path, capsys):
    out = tmp_path / "compare"
    argv = [*SHORT, "--out", str(out)]
    assert compare.main(argv) == 0
    capsys.readouterr()
    (out / "old.png").write_bytes(b"a past run's")
    assert "--overwrite" in one_line_error(capsys, argv)
    assert (out / "old.png").exists()
    assert compare.main([*argv, "--overwrite"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "0-ebvs-EBVSReach-v1",
        "compare.md",
        "compare.png",
    ]
    assert "| ebvs | EBVSReach-v1 | triangle | 1 |" in (out / "compare.md").read_text()
    kept = json.loads((out / "0-ebvs-EBVSReach-v1" / "episodes.json").read_text())
    assert [e["shape"] for e in kept] == ["triangle"]  # each policy's episodes, as they end


def test_help_shows_every_default(capsys):
    with pytest.raises(SystemExit) as exit_info:
        compare.main(["--help"])
    assert exit_info.value.code == 0
    shown = " ".join(capsys.readouterr().out.split())
    for default in ("ebvs_gym/EBVSPick-v0 and ebvs_gym/EBVSReach-v0", "10", "out/compare"):
        assert f"(default: {default})" in shown


def test_the_pictures_panels_read_their_columns_over_all_shapes():
    """compare.png's three panels: success, mean grasp error and mean time of each policy's
    "all" row, '-' (no grasp) as NaN, found by name in the pick-and-place columns too."""
    from ebvs_gym.train.compare import COLUMNS, PLACE_COLUMNS, overall_figures

    rows = [
        ["ebvs", "EBVSPick-v1", "triangle", "20", "95%", "1.0", "2.0", "9.0", "1", "0", "-"],
        ["ebvs", "EBVSPick-v1", "all", "60", "100%", "1.9", "8.4", "15.0", "3", "0", "-"],
        ["ebvs", "EBVSReach-v1", "all", "60", "90%", "-", "-", "4.5", "0", "0", "-"],
    ]
    figures = overall_figures(rows, COLUMNS)
    assert figures["success"] == [100.0, 90.0] and figures["mean time (s)"] == [15.0, 4.5]
    assert figures["mean e_grasp (mm)"][0] == 1.9 and math.isnan(figures["mean e_grasp (mm)"][1])
    placed = [[*r[:7], "2.4", "3.0", *r[7:]] for r in rows]
    assert overall_figures(placed, PLACE_COLUMNS)["mean time (s)"] == [15.0, 4.5]
