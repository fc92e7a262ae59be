"""bench/bench_real_shapes.py without the real data: its reader of an Event Camera Dataset
sequence, its matching of corners to marked vertices, its tables and pictures, on small
synthetic recordings written in the dataset's text format."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from ebvs_gym.events import EventFileError
from ebvs_gym.perception import PerceptionConfig
from ebvs_gym.perception.grouping import CornerGroup
from ebvs_gym.testing import Trajectory, polygon_events, regular_polygon

BENCH = Path(__file__).resolve().parent.parent / "bench"
CALIB = "199.092366542 198.82882047 132.192071378 110.712660011 -0.368 0.15 -0.0003 -0.0008 0.0\n"


@pytest.fixture(scope="module")
def bench():
    sys.path.insert(0, str(BENCH))  # the bench's own imports (common, bench_perception)
    try:
        import bench_real_shapes
    finally:
        sys.path.remove(str(BENCH))
    return bench_real_shapes


def write_sequence(directory: Path, events: np.ndarray, calib: str = CALIB) -> Path:
    """A sequence directory as the Event Camera Dataset writes it: t in seconds, 9 decimals."""
    directory.mkdir()
    lines = [f"{t * 1e-6:.9f} {x} {y} {p}" for t, x, y, p in events.tolist()]
    (directory / "events.txt").write_text("\n".join(lines) + "\n")
    (directory / "calib.txt").write_text(calib)
    return directory


TRIANGLE = regular_polygon(3, 25, 0.2)
SQUARE = regular_polygon(4, 20, 0.5)
PATHS = (Trajectory((60, 60), (40.0, 15.0)), Trajectory((170, 110), (-30.0, 35.0)))
DURATION_S = 0.4


@pytest.fixture(scope="module")
def two_polygons():
    """A triangle and a square crossing the view apart, 0.4 s."""
    return polygon_events([TRIANGLE, SQUARE], list(PATHS), DURATION_S, t0_us=43_499_029)


def test_the_reader_gives_the_events_and_calibration_as_written(bench, tmp_path, two_polygons):
    events, calib = bench.read_sequence(write_sequence(tmp_path / "seq", two_polygons))
    np.testing.assert_array_equal(events, two_polygons)  # microseconds survive 9 decimals
    assert (calib.fx, calib.fy, calib.cx, calib.cy) == (
        199.092366542,
        198.82882047,
        132.192071378,
        110.712660011,
    )
    assert calib.distortion == (-0.368, 0.15, -0.0003, -0.0008, 0.0)


def test_a_truncated_events_file_names_its_line(bench, tmp_path, two_polygons):
    directory = write_sequence(tmp_path / "seq", two_polygons[:50])
    text = (directory / "events.txt").read_text()
    (directory / "events.txt").write_text(text[: text.rindex(" ", 0, -3)])  # "t x" at the end
    with pytest.raises(EventFileError, match=r"events\.txt: malformed line 50 "):
        bench.read_sequence(directory)


@pytest.mark.parametrize(
    ("calib", "message"),
    [
        (None, r"calib\.txt: no such file"),
        ("199 198 132 110 -0.3 0.1 0 0\n", r"calib\.txt: expected .* got 8 field\(s\)"),
        ("199 198 132 110 -0.3 0.1 0 0 k3\n", r"calib\.txt: expected .* got 9 field\(s\)"),
        ("0 198 132 110 -0.3 0.1 0 0 0\n", r"calib\.txt: expected .* focal lengths positive"),
    ],
)
def test_a_bad_calibration_is_named(bench, tmp_path, two_polygons, calib, message):
    directory = write_sequence(tmp_path / "seq", two_polygons[:5], calib or "")
    if calib is None:
        (directory / "calib.txt").unlink()
    with pytest.raises(EventFileError, match=message):
        bench.read_sequence(directory)


def test_an_empty_events_file_is_refused(bench, tmp_path):
    directory = tmp_path / "seq"
    directory.mkdir()
    (directory / "events.txt").write_text("")
    (directory / "calib.txt").write_text(CALIB)
    with pytest.raises(EventFileError, match=r"events\.txt: holds no events"):
        bench.read_sequence(directory)


def test_matching_counts_hits_misses_and_false_corners(bench):
    shapes = {"a": np.array([[10.0, 10.0], [20.0, 10.0]]), "b": np.array([[50.0, 50.0]])}
    corners = np.array(
        [
            [11.0, 10.0],  # a's first vertex, 1 px
            [10.0, 13.0],  # 3 px from it too, but it is taken: false
            [53.0, 54.0],  # b's, exactly at the radius: a hit
            [20.0, 15.1],  # 5.1 px from a's second: false
        ]
    )
    match = bench.match_corners(corners, shapes, radius_px=5.0)
    assert match.hits == {"a": 1, "b": 1}
    assert match.totals == {"a": 2, "b": 1}
    assert match.errors == {"a": [1.0], "b": [5.0]}
    assert match.n_false == 2
    assert match.owner == ["a", None, "b", None]


def test_matching_takes_the_nearest_pairs_first(bench):
    # The corner at x=4 is nearer the vertex at x=6 (2 px) than the one at x=0 (4 px): it
    # takes x=6, and the corner at x=9 (3 px from x=6) is left with none within the radius.
    shapes = {"edge": np.array([[0.0, 0.0], [6.0, 0.0]])}
    match = bench.match_corners(np.array([[4.0, 0.0], [9.0, 0.0]]), shapes, radius_px=5.0)
    assert match.owner == ["edge", None]
    assert match.errors == {"edge": [2.0]}


def test_matching_without_corners_misses_every_vertex(bench):
    match = bench.match_corners(np.empty((0, 2)), {"t": TRIANGLE}, radius_px=5.0)
    assert match.hits == {"t": 0} and match.totals == {"t": 3} and match.n_false == 0
    assert "| all | 3 | 0 | 3 | - |" in bench.match_table(match)


def test_the_match_table_lists_each_shape_then_all(bench):
    shapes = {"a": np.array([[0.0, 0.0], [30.0, 0.0]]), "b": np.array([[60.0, 0.0]])}
    match = bench.match_corners(np.array([[1.0, 0.0], [30.0, 2.0], [90.0, 0.0]]), shapes, 5.0)
    rows = bench.match_table(match).splitlines()
    assert rows[2:5] == [
        "| a | 2 | 2 | 0 | 1.50 |",
        "| b | 1 | 0 | 1 | - |",
        "| all | 3 | 2 | 1 | 1.50 |",
    ]
    assert rows[-1] == "false corners (near no marked vertex): 1"


def test_the_groups_table_names_the_shapes_each_group_hits(bench):
    shapes = {"tri": np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 8.0]]), "dot": np.array([[90.0, 0]])}
    corners = np.array([[0.0, 1.0], [10.0, 1.0], [5.0, 9.0], [90.0, 1.0], [200.0, 0.0]])
    match = bench.match_corners(corners, shapes, 3.0)
    groups = [
        CornerGroup(corners[[0, 1, 2, 3]], np.array([26.25, 2.75]), 63.8, False, np.arange(4)),
        CornerGroup(corners[[4]], corners[4], 0.0, True, np.array([4])),
    ]
    assert bench.groups_table(groups, match).splitlines()[2:] == [
        "| 0 | 4 | (26, 3) | 63.8 | no | tri 3, dot 1 |",
        "| 1 | 1 | (200, 0) | 0.0 | yes | - |",
    ]


def test_a_marked_shape_is_named_by_its_vertex_count_and_size(bench):
    prior = bench.marked_prior(np.array([[0.0, 0.0], [12.0, 0.0], [0.0, 9.0]]))
    assert prior.n_corners == 3
    assert prior.size_px_range == pytest.approx((np.hypot(8, 3),) * 2)  # from the mean (4, 3)


def test_the_choices_table_names_the_group_each_target_picks(bench):
    shapes = {
        "tri": np.array([[100.0, 80.0], [110.0, 80.0], [105.0, 88.0]]),  # near the centre
        "sq": np.array([[10.0, 10.0], [30.0, 10.0], [30.0, 30.0], [10.0, 30.0]]),
        "pair": np.array([[200.0, 10.0], [210.0, 10.0]]),  # two vertices: never a target
    }
    corners = np.concatenate(list(shapes.values()))
    match = bench.match_corners(corners, shapes, 1.0)

    def closed_group(rows):
        points = corners[rows]
        size = float(np.hypot(*(points - points.mean(axis=0)).T).max())
        return CornerGroup(points, points.mean(axis=0), size, True, np.array(rows))

    groups = [closed_group([3, 4, 5, 6]), closed_group([0, 1, 2]), closed_group([7, 8])]
    marks = bench.Marks(shapes, 100)
    rows = bench.choices_table(groups, match, marks, PerceptionConfig().grouping).splitlines()
    assert rows[2:] == [
        "| none (nearest the centre) | 1 | tri 3 |",
        "| tri | 1 | tri 3 |",
        "| sq | 0 | sq 4 |",
    ]


def test_a_synthetic_recording_through_the_bench(bench, tmp_path, two_polygons):
    """The pipeline over a recording read back from the dataset's format finds the two
    polygons' seven vertices within 5 px, and the grouping puts them in two closed groups."""
    events, _ = bench.read_sequence(write_sequence(tmp_path / "seq", two_polygons))
    pipe = bench.run_pipeline(events, PerceptionConfig())
    end_s = (pipe.time_us - 43_499_029) * 1e-6
    shapes = {
        "triangle": PATHS[0].vertices(TRIANGLE, end_s),
        "square": PATHS[1].vertices(SQUARE, end_s),
    }
    match = bench.match_corners(pipe.corners, shapes, 5.0)
    assert match.hits == {"triangle": 3, "square": 4} and match.n_false == 0
    groups = bench.groups_of(pipe, 10_000)
    assert [len(g.corners) for g in groups] == [4, 3]
    assert all(g.closed for g in groups)
    assert {match.owner[i] for i in groups[0].index} == {"square"}


def test_the_pictures_are_written_at_twice_the_sensor(bench, tmp_path, two_polygons):
    events = two_polygons
    pipe = bench.run_pipeline(events, PerceptionConfig())
    marks = bench.Marks({"t": PATHS[0].vertices(TRIANGLE, DURATION_S)}, 500)
    groups = bench.groups_of(pipe, 10_000)
    paths = bench.write_pictures(tmp_path / "seq", pipe, events[-500:], marks, groups)
    assert [p.name for p in paths] == ["seq_events.png", "seq_heatmap.png", "seq_groups.png"]
    for path in paths:
        assert cv2.imread(str(path)).shape == (360, 480, 3)


def test_the_marks_of_each_sequence_read(bench):
    for path in sorted((BENCH / "real_shapes").glob("*.yaml")):
        marks = bench.read_marks(path)
        assert marks.window_events > 0 and marks.shapes, path.name
        for vertices in marks.shapes.values():
            assert np.all((vertices >= 0) & (vertices < (240, 180))), path.name


def test_marks_without_their_window_are_refused(bench, tmp_path):
    path = tmp_path / "seq.yaml"
    path.write_text("shapes: {t: [[1, 2], [3, 4], [5, 6]]}\n")
    with pytest.raises(ValueError, match=re.escape("needs 'shapes' and 'marked_on: {last_events")):
        bench.read_marks(path)
    path.write_text("marked_on: {last_events: 10}\nshapes: {t: [1, 2]}\n")
    with pytest.raises(ValueError, match=r"shape 't' needs a list of \[x, y\] vertices"):
        bench.read_marks(path)


def test_the_bench_reports_a_sequence_with_its_marks(
    bench, tmp_path, two_polygons, capsys, monkeypatch
):
    monkeypatch.setattr(bench, "realistic_stream", lambda: two_polygons)  # a fast reference
    write_sequence(tmp_path / "two", two_polygons)
    end_s = (two_polygons["t"][-1] - 43_499_029) * 1e-6
    marks = {
        "marked_on": {"last_events": 2000},
        "shapes": {
            "triangle": PATHS[0].vertices(TRIANGLE, end_s).tolist(),
            "square": PATHS[1].vertices(SQUARE, end_s).tolist(),
        },
    }
    (tmp_path / "two.yaml").write_text(yaml.safe_dump(marks))
    argv = [str(tmp_path / "two"), "--marks", str(tmp_path), "--repeats", "1"]
    bench.main([*argv, "--pictures", str(tmp_path)])
    out = capsys.readouterr().out
    assert "| all | 7 | 7 | 0 |" in out
    assert "false corners (near no marked vertex): 0" in out
    assert (tmp_path / "real_shapes_two_groups.png").is_file()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--marks", "{tmp}"], r"{tmp}/two\.yaml: no marks for this sequence"),
        (["--marks", "{tmp}", "--config", "{tmp}/bad.yaml"], r"bench_real_shapes: .*nonsense"),
    ],
)
def test_the_bench_names_what_it_cannot_read(bench, tmp_path, two_polygons, args, message):
    write_sequence(tmp_path / "two", two_polygons[:10])
    (tmp_path / "bad.yaml").write_text("nonsense: 1\n")
    argv = [str(tmp_path / "two"), *(a.format(tmp=tmp_path) for a in args)]
    with pytest.raises(SystemExit, match=message.format(tmp=re.escape(str(tmp_path)))):
        bench.main(argv)
