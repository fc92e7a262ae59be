"""Every program's command-line mistakes: one line on stderr and exit status 2, an output that
cannot be written refused before any work, overrides named as the command line's, help in
plain text with the names it may take; and ebvs-eval's table and closing lines."""

import json
import re
from importlib.metadata import entry_points
from pathlib import Path

import numpy as np
import pytest
from ebvs_gym.configs import shipped_names
from ebvs_gym.train import calibrate, compare, evaluate, record, sweep, train
from ebvs_gym.train.records import EpisodeResult
from ebvs_gym.train.tables import format_table, summarise, time_column

import ebvs_gym
from ebvs_gym.envs.config import preset_names
from ebvs_gym.perception import cli as perceive

PICK, REACH, PICK_V1, REACH_V1 = ebvs_gym.ENV_IDS[:4]
SHORT = ["--env", REACH_V1, "--shape", "triangle", "--episodes", "1", "--max-episode-steps", "3"]
ROOT = Path(__file__).resolve().parents[1]


def one_line_error(capsys, main, argv: list[str], prog: str) -> str:
    """``main(argv)``'s stderr, checked to be one line with exit status 2."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"{prog}: error: "), err
    return err


@pytest.fixture
def unwritable_outputs(tmp_path) -> list[tuple[str, str]]:
    """Paths no program can write, with what its error says: under /proc, under a file."""
    (tmp_path / "notes.txt").write_text("a file, not a folder\n")
    return [
        ("/proc/x", "nothing can be written in /proc"),
        (str(tmp_path / "notes.txt" / "x"), f"{tmp_path / 'notes.txt'} is a file, not a folder"),
    ]


@pytest.mark.parametrize(
    ("main", "prog", "argv"),
    [
        (evaluate.main, "ebvs-eval", [*SHORT, "--out", "{out}"]),
        (evaluate.main, "ebvs-eval", [*SHORT, "--out", "{tmp}/e", "--video", "{out}/e.mp4"]),
        (evaluate.main, "ebvs-eval", [*SHORT, "--out", "{tmp}/e", "--plot", "{out}/p.png"]),
        (compare.main, "ebvs-compare", ["--policy", "ebvs", *SHORT, "--out", "{out}"]),
        (calibrate.main, "ebvs-calibrate", ["--episodes", "1", "--out", "{out}/p.yaml"]),
    ],
    ids=["eval --out", "eval --video", "eval --plot", "compare --out", "calibrate --out"],
)
def test_an_unwritable_output_is_one_line(tmp_path, capsys, unwritable_outputs, main, prog, argv):
    for out, says in unwritable_outputs:
        given = [a.format(out=out, tmp=tmp_path) for a in argv]
        err = one_line_error(capsys, main, given, prog)
        assert says in err, err
    assert not (tmp_path / "e").exists()  # refused before anything was written


def test_an_unwritable_dataset_folder_is_one_line(tmp_path, capsys, unwritable_outputs):
    argv = ["--policy", "ebvs", "--env", REACH_V1, "--episodes", "1", "--obs-mode", "state",
            "--out", "x", "--data-path"]  # fmt: skip
    for out, says in unwritable_outputs:
        err = one_line_error(capsys, record.main, [*argv, out], "ebvs-record")
        assert f"--data-path {out}: {says}" in err, err


def test_an_unwritable_run_folder_is_one_line(capsys, unwritable_outputs):
    for out, says in unwritable_outputs:
        argv = ["ppo_reach_v1_state", f"runs_dir={out}", "total_steps=0"]
        err = one_line_error(capsys, train.main, argv, "ebvs-train")
        assert "the run folder" in err and says in err, err


def test_an_unwritable_video_of_perception_is_one_line(tmp_path, capsys, unwritable_outputs):
    from ebvs_gym.testing import Trajectory, polygon_events, regular_polygon

    events = polygon_events(
        regular_polygon(4, 25, 0.3), Trajectory((80.0, 70.0), (50.0, 20.0)), 0.1
    )
    recording = tmp_path / "rec.npz"
    np.savez(recording, **{f: events[f] for f in "txyp"})  # no sensor size in it
    for out, says in unwritable_outputs:
        assert perceive.main([str(recording), "--out", f"{out}.mp4"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and says in err, err
    assert perceive.main([str(recording), "--out", str(tmp_path / "v.mp4")]) == 2
    err = capsys.readouterr().err  # the flag named, not load_events' argument
    assert err.count("\n") == 1 and "pass --sensor-size W H" in err, err
    assert "sensor_size=" not in err


def test_perceives_argparse_errors_are_one_line(capsys):
    err = one_line_error(capsys, perceive.main, ["rec.npz"], "ebvs-perceive")
    assert "--out" in err


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("scene.camra.x=1", "'scene'"),
        ("env_config.scene.camra.x=1", "'camra'"),
        ("total_steps=-1", "total_steps=-1 is outside"),
    ],
)
def test_a_bad_override_is_named_as_the_command_lines(capsys, override, key):
    argv = ["ppo_reach_v1_features", "seed=3", override]
    err = one_line_error(capsys, train.main, argv, "ebvs-train")
    assert f"override {override} on the command line: " in err and key in err, err
    assert ".yaml" not in err  # the file is not to blame


def test_a_bad_key_in_the_file_is_named_as_the_files(tmp_path, capsys):
    config = tmp_path / "mine.yaml"
    config.write_text("env_id: ebvs_gym/EBVSReach-v1\nscene: {camra: 1}\n")
    err = one_line_error(capsys, train.main, [str(config), "seed=3"], "ebvs-train")
    assert f"unknown key(s) 'scene' in {config}" in err and "command line" not in err, err


def test_sweeps_errors_are_one_line(capsys):
    err = one_line_error(capsys, sweep.main, ["ppo_nothing"], "ebvs-sweep")
    assert "shipped training configs: bc_pick_v1_features" in err


PROGRAMS = sorted(
    (e for e in entry_points(group="console_scripts") if e.name.startswith("ebvs-")),
    key=lambda e: e.name,
)
MARKUP = re.compile(r"``|:\w+:`|`")


@pytest.mark.parametrize("program", PROGRAMS, ids=[e.name for e in PROGRAMS])
def test_help_is_plain_text_and_lists_the_names_it_takes(capsys, program):
    with pytest.raises(SystemExit) as exit_info:
        program.load()(["--help"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    assert "usage" in text and not MARKUP.search(text), text
    flat = " ".join(text.split())
    if "--config" in text and program.name != "ebvs-perceive":  # an env config: the presets
        assert f"a preset ({', '.join(preset_names())}) or a YAML path" in flat, flat
    if "--policy" in text and program.name != "ebvs-calibrate":
        assert f"ebvs:NAME names a shipped config ({', '.join(shipped_names('policy'))})" in flat
    if program.name in ("ebvs-train", "ebvs-sweep"):
        assert ", ".join(shipped_names("train")) in flat


def result(shape: str, success: bool = True) -> EpisodeResult:
    return EpisodeResult(shape, 0, success, 3.0, 1, 2, 100, 2.0, 1.0, "", 50)


def test_the_table_compares_like_with_like():
    """One shape: its row beside the paper's, the 'all' row (over that shape alone) beside
    nothing; the three: 'all' beside the paper's 15 trials."""
    one = format_table(summarise([result("triangle")])).splitlines()
    assert one[2].startswith("| triangle | 1 (5) | 100% (100%) | 3.0 (10.2)")
    assert one[3].startswith("| all | 1 (-) | 100% | 3.0 | 3.0 | 1 |")
    three = format_table(summarise([result(s) for s in ("triangle", "rectangle", "pentagon")]))
    assert "| all | 3 (15) | 100% (100%) | 3.0 (16.1)" in three


def test_reach_times_the_success_not_a_grasp():
    assert time_column(REACH) == time_column(REACH_V1) == "mean time to success (s)"
    assert time_column(PICK) == time_column(PICK_V1) == "mean time to grasp (s)"
    head = format_table(summarise([result("triangle")]), False, time_column(REACH)).splitlines()
    assert head[0].endswith("| mean time to success (s) |")


def test_ebvs_eval_says_it_compiles_and_where_it_wrote(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(evaluate, "kernels_cached", lambda: False)  # a first run
    out = tmp_path / "eval"
    video, plot = out / "episode.mp4", out / "path.png"
    argv = [*SHORT, "--out", str(out), "--video", str(video), "--plot", str(plot)]
    assert evaluate.main(argv) == 0
    captured = capsys.readouterr()
    assert captured.err.startswith("ebvs-eval: the first run compiles")
    assert "cached" in captured.err.splitlines()[0] or "cache" in captured.err.splitlines()[0]
    stdout = captured.out.splitlines()
    assert "mean time to success (s)" in stdout[0]  # Reach
    assert stdout[-4:] == [
        f"table: {out / 'table.md'} (its numbers: {out / 'summary.json'})",
        f"per-episode results: {out / 'episodes.json'}, {out / 'episodes.csv'}",
        f"video of the first episode: {video}",
        f"path of the first episode: {plot}",
    ]
    assert (out / "table.md").read_text().splitlines()[0] == stdout[0]
    assert json.loads((out / "summary.json").read_text())["all"]["trials"] == 1


def test_make_eval_installs_only_the_extras_it_uses():
    makefile = (ROOT / "Makefile").read_text()
    eval_rule = re.search(r"^eval: *(.*)$", makefile, re.M).group(1).split()
    assert eval_rule == ["eval-setup"]
    recipe = re.search(r"^eval-setup:.*\n((?:\t.*\n)+)", makefile, re.M).group(1)
    assert "-e '.[train,video]'" in recipe
    setup = re.search(r"^setup:.*\n((?:\t.*\n)+)", makefile, re.M).group(1)
    assert all(extra in setup for extra in ("train", "video", "ray", "dev"))
    assert re.search(r"^test: *setup", makefile, re.M)
