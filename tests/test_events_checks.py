"""Event files' checks, fault by fault: each error names the file, the event or line, and the
fault; every border of the sensor and of the fields' ranges; the readers' less common paths."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

from ebvs_gym.events import EVENT_DTYPE, EventFileError, load_events, save_events

W, H = 7, 5  # width != height


def events_of(*rows) -> np.ndarray:
    """Events from ``(t, x, y, p)`` rows."""
    return np.array(list(rows), dtype=EVENT_DTYPE)


def write_npz(path: Path, **arrays) -> Path:
    np.savez(path, **arrays)
    return path


def columns(events: np.ndarray) -> dict[str, np.ndarray]:
    return {f: events[f] for f in ("t", "x", "y", "p")}


def test_the_first_event_that_goes_back_is_named(tmp_path: Path) -> None:
    # Equal times are sorted; event 3 is the first to go back (and 4 goes forward again).
    events = events_of((10, 0, 0, 1), (20, 1, 0, 1), (20, 2, 0, 0), (15, 3, 0, 1), (30, 4, 0, 0))
    path = write_npz(tmp_path / "rec.npz", **columns(events), width=W, height=H)
    with pytest.raises(EventFileError, match=r"rec\.npz: .*\(event 3 goes back\)$"):
        load_events(path)
    with pytest.raises(EventFileError, match=r"out\.npz: events are not sorted .*event 3 goes"):
        save_events(tmp_path / "out.npz", events, (W, H))


def test_events_on_every_border_of_the_sensor_are_inside(tmp_path: Path) -> None:
    events = events_of((1, 0, 0, 1), (2, W - 1, 0, 0), (3, 0, H - 1, 1), (4, W - 1, H - 1, 0))
    save_events(tmp_path / "rec.npz", events, (W, H))
    loaded, size = load_events(tmp_path / "rec.npz")
    np.testing.assert_array_equal(loaded, events)
    assert size == (W, H)


@pytest.mark.parametrize(("x", "y"), [(W, 0), (0, H), (W, H), (W + 3, H - 1)])
def test_an_event_past_the_right_or_bottom_border_is_named(tmp_path: Path, x, y) -> None:
    events = events_of((1, 0, 0, 1), (2, 1, 1, 0), (3, x, y, 1))
    path = write_npz(tmp_path / "rec.npz", **columns(events), width=W, height=H)
    message = rf"rec\.npz: event 2 at \(x={x}, y={y}\) lies outside the 7 x 5 sensor$"
    with pytest.raises(EventFileError, match=message):
        load_events(path)
    with pytest.raises(EventFileError, match=message.replace("rec", "out")):
        save_events(tmp_path / "out.npz", events, (W, H))


@pytest.mark.parametrize(
    ("line", "fault"),
    [
        ("0.000003 -1 4 1", r"a coordinate that is not an integer in \[0, 65535\]"),
        ("0.000003 3 -1 1", r"a coordinate that is not an integer in \[0, 65535\]"),
        ("0.000003 3 4.5 1", r"a coordinate that is not an integer in \[0, 65535\]"),
        ("0.000003 65536 4 1", r"a coordinate that is not an integer in \[0, 65535\]"),
        ("0.000003 3 65536 1", r"a coordinate that is not an integer in \[0, 65535\]"),
        ("0.000003 3 4 0.5", "a polarity other than 0 or 1"),
        ("0.000003 3 4 -2", "a polarity other than 0 or 1"),
    ],
)
def test_each_bad_field_alone_is_named_with_its_event(tmp_path: Path, line: str, fault: str):
    path = tmp_path / "bad.txt"
    path.write_text(f"0.000001 0 0 1\n0.000002 1 1 0\n{line}\n")
    with pytest.raises(EventFileError, match=rf"^{path}: event 2 has {fault}$"):
        load_events(path, sensor_size=(65_536, 65_536))


def test_the_largest_coordinates_fit_a_sensor_of_65536(tmp_path: Path) -> None:
    path = tmp_path / "big.txt"
    path.write_text("0.000001 65535 0 1\n0.000002 0 65535 0\n0.000003 65535 65535 1\n")
    events, size = load_events(path, sensor_size=(65_536, 65_536))
    assert events["x"].tolist() == [65_535, 0, 65_535] and size == (65_536, 65_536)
    assert events["y"].tolist() == [0, 65_535, 65_535]


@pytest.mark.parametrize("sign", [1, -1])
def test_timestamps_past_two_to_the_62_are_rejected(tmp_path: Path, sign: int) -> None:
    limit = 2**62
    ok = events_of((sign * limit, 0, 0, 1))
    path = write_npz(tmp_path / "ok.npz", **columns(ok), width=W, height=H)
    assert load_events(path)[0]["t"].tolist() == [sign * limit]
    far = sign * (limit + 4_096)  # the next float64 above 2**62 is 2**62 + 1024
    bad = events_of((0, 0, 0, 1), (far, 0, 0, 1)) if sign > 0 else events_of((far, 0, 0, 1))
    path = write_npz(tmp_path / "far.npz", **columns(bad), width=W, height=H)
    index = 1 if sign > 0 else 0
    with pytest.raises(
        EventFileError,
        match=rf"far\.npz: event {index} has a timestamp out of the int64 microsecond range$",
    ):
        load_events(path)


def test_a_bad_npz_event_is_named_with_the_file(tmp_path: Path) -> None:
    events = events_of((1, 0, 0, 1), (2, 1, 1, 0), (3, 2, 2, 1))
    fields = columns(events)
    fields["p"] = np.array([1, 0, 2], np.int8)
    path = write_npz(tmp_path / "bad.npz", **fields, width=W, height=H)
    with pytest.raises(EventFileError, match=r"bad\.npz: event 2 has a polarity other than"):
        load_events(path)


def test_npz_missing_fields_are_listed(tmp_path: Path) -> None:
    events = events_of((1, 0, 0, 1))
    path = write_npz(tmp_path / "ty.npz", t=events["t"], y=events["y"], width=W, height=H)
    with pytest.raises(EventFileError, match=r"ty\.npz: missing field\(s\) x, p$"):
        load_events(path)


@pytest.mark.parametrize("shape", ["lengths", "2-d"])
def test_npz_fields_of_other_shapes_are_rejected(tmp_path: Path, shape: str) -> None:
    events = events_of((1, 0, 0, 1), (2, 1, 1, 0))
    fields = columns(events)
    if shape == "lengths":
        fields["x"] = fields["x"][:1]
    else:
        fields = {f: np.stack([a, a]) for f, a in fields.items()}  # equal shapes, but 2-D
    path = write_npz(tmp_path / "odd.npz", **fields, width=W, height=H)
    with pytest.raises(EventFileError, match=r"odd\.npz: fields t, x, y, p differ in shape"):
        load_events(path)


@pytest.mark.parametrize("given", ["width", "height"])
def test_npz_with_one_of_width_and_height_is_rejected(tmp_path: Path, given: str) -> None:
    events = events_of((1, 0, 0, 1))
    path = write_npz(tmp_path / "half.npz", **columns(events), **{given: 10})
    with pytest.raises(EventFileError, match=r"half\.npz: has one of width/height but not"):
        load_events(path, sensor_size=(10, 10))


class _Exploit:
    """Unpickling it would set ``ran``: np.load must not unpickle event files."""

    ran = False

    def __reduce__(self):
        return (_Exploit._run, ())

    @staticmethod
    def _run():
        _Exploit.ran = True
        return 0


def test_npz_with_a_pickled_object_is_refused_without_unpickling(tmp_path: Path) -> None:
    events = events_of((1, 0, 0, 1))
    fields = columns(events)
    fields["p"] = np.array([_Exploit()], dtype=object)
    path = write_npz(tmp_path / "pickle.npz", **fields, width=W, height=H)
    _Exploit.ran = False
    with pytest.raises(EventFileError, match=r"pickle\.npz: not a readable \.npz file"):
        load_events(path)
    assert not _Exploit.ran


@pytest.mark.parametrize(
    ("body", "line"),
    [
        ("# a comment\n\n0.000001 0 0 1\n0.000002 1 x 0\n0.000003 2 2 1\n", 4),
        ("0.000001 0 0 1 # one # two\n0.000002 1 1\n0.000003 2 2 1\n", 2),
        ("\n0.000001 0 0 1\n\n0.000002 1 1 0 1\n0.000003 2 2 1\n0.000004 3 3 0\n", 4),
        ("0.000001 0 0 1_0\n", 1),  # float() reads 1_0, loadtxt does not: the one line
    ],
)
def test_the_malformed_line_is_named_past_comments_and_blanks(tmp_path: Path, body, line):
    path = tmp_path / "bad.txt"
    path.write_text(body)
    with pytest.raises(EventFileError, match=rf"bad\.txt: malformed line {line} \(expected"):
        load_events(path, sensor_size=(W, H))


def test_text_with_three_fields_a_line_and_a_bad_header(tmp_path: Path) -> None:
    three = tmp_path / "three.txt"
    three.write_text("0.000001 0 0\n0.000002 1 1\n")
    with pytest.raises(
        EventFileError, match=r"three\.txt: lines have 3 fields, expected 't x y p'"
    ):
        load_events(three, sensor_size=(W, H))
    header = tmp_path / "header.txt"
    header.write_text("7.5 5\n0.000001 0 0 1\n")
    with pytest.raises(EventFileError, match=r"header\.txt: line 1 is not a 'width height' header"):
        load_events(header)


@pytest.mark.parametrize(
    "size", [(0, H), (W, 0), (-1, H), (65_537, 1), (1, 65_537), (W, H, 1), "7x5", (W,)]
)
def test_a_bad_sensor_size_is_named_with_the_file(tmp_path: Path, size) -> None:
    events = events_of((1, 0, 0, 1))
    path = write_npz(tmp_path / "rec.npz", **columns(events))
    message = r"rec\.npz: sensor_size must be "
    message += "positive" if isinstance(size, tuple) and len(size) == 2 else r"\(width, height\)"
    with pytest.raises(EventFileError, match=message):
        load_events(path, sensor_size=size)
    with pytest.raises(EventFileError, match=message.replace("rec", "out")):
        save_events(tmp_path / "out.npz", events, size)


@pytest.mark.parametrize("size", [(1, 1), (65_536, 1), (1, 65_536)])
def test_the_smallest_and_largest_sensor_sizes_are_accepted(tmp_path: Path, size) -> None:
    events = events_of((1, 0, 0, 1))
    save_events(tmp_path / "rec.npz", events, size)
    assert load_events(tmp_path / "rec.npz")[1] == size
    assert load_events(tmp_path / "rec.npz", sensor_size=size)[1] == size


def test_an_unknown_suffix_lists_the_known_ones(tmp_path: Path) -> None:
    with pytest.raises(EventFileError, match=r"known: \.npz, \.txt, \.aedat4$"):
        load_events(tmp_path / "rec.csv")


class _FakeDecoder:
    """Stands in for ``aedat.Decoder``: the streams and packets a test gives."""

    streams: ClassVar[dict] = {}
    packets: ClassVar[list] = []

    def __init__(self, path: str) -> None:
        self.path = path

    def id_to_stream(self) -> dict:
        return self.streams

    def __iter__(self):
        return iter(self.packets)


def aedat_packet(stream_id: int, rows, fields=("t", "x", "y", "on")) -> dict:
    dtype = {"t": np.int64, "x": np.uint16, "y": np.uint16, "on": np.bool_}
    array = np.array([tuple(r[: len(fields)]) for r in rows], dtype=[(f, dtype[f]) for f in fields])
    return {"stream_id": stream_id, "events": array}


@pytest.fixture
def fake_aedat(monkeypatch: pytest.MonkeyPatch, tmp_path: Path):
    aedat = pytest.importorskip("aedat")
    monkeypatch.setattr(aedat, "Decoder", _FakeDecoder)
    path = tmp_path / "rec.aedat4"
    path.write_bytes(b"stand-in")
    return path


def test_aedat4_reads_only_the_first_event_stream(fake_aedat: Path, monkeypatch) -> None:
    camera = {"type": "events", "width": W, "height": H}
    monkeypatch.setattr(_FakeDecoder, "streams", {3: dict(camera), 1: camera, 2: {"type": "imu"}})
    packets = [
        aedat_packet(1, [(10, 1, 2, True), (20, 6, 4, False)]),
        {"stream_id": 2, "imu": np.zeros(3)},
        aedat_packet(3, [(15, 0, 0, True)]),  # the second camera
        aedat_packet(1, [(30, 0, 4, True)]),
    ]
    monkeypatch.setattr(_FakeDecoder, "packets", packets)
    events, size = load_events(fake_aedat)
    assert events["t"].tolist() == [10, 20, 30] and size == (W, H)
    assert events["x"].tolist() == [1, 6, 0] and events["y"].tolist() == [2, 4, 4]
    assert events["p"].tolist() == [1, 0, 1]


def test_aedat4_without_events_or_with_odd_packets_is_named(fake_aedat: Path, monkeypatch):
    monkeypatch.setattr(_FakeDecoder, "streams", {0: {"type": "frame"}})
    with pytest.raises(EventFileError, match=r"rec\.aedat4: the AEDAT4 file has no event stream"):
        load_events(fake_aedat)
    monkeypatch.setattr(_FakeDecoder, "streams", {0: {"type": "events", "width": W, "height": H}})
    monkeypatch.setattr(_FakeDecoder, "packets", [aedat_packet(0, [(1, 0, 0)], ("t", "x", "y"))])
    with pytest.raises(EventFileError, match=r"rec\.aedat4: AEDAT4 event packet misses .*'on'"):
        load_events(fake_aedat)


def test_event_image_paints_each_corner_of_an_asymmetric_sensor_alone() -> None:
    from ebvs_gym.events import OFF_COLOUR, ON_COLOUR, event_image

    corners = [(0, 0, 1), (W - 1, 0, 0), (0, H - 1, 0), (W - 1, H - 1, 1)]
    for x, y, p in corners:
        image = event_image(events_of((1, x, y, p)), (W, H), background=(0, 0, 0))
        assert image.shape == (H, W, 3)
        expected = np.zeros((H, W, 3), np.uint8)
        expected[y, x] = ON_COLOUR if p else OFF_COLOUR
        np.testing.assert_array_equal(image, expected)
    empty = event_image(np.empty(0, EVENT_DTYPE), (W, H), (1, 2, 3))
    assert (empty == np.array([1, 2, 3], np.uint8)).all()
