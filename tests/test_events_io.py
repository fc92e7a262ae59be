"""Event files: .npz round trip, Event Camera Dataset text, AEDAT4; errors name the file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ebvs_gym.events import EVENT_DTYPE, EventFileError, load_events, save_events

W, H = 240, 180


def random_events(n: int, seed: int = 0, t0: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    events = np.empty(n, EVENT_DTYPE)
    events["t"] = t0 + np.sort(rng.integers(0, 1_000_000, n))
    events["x"] = rng.integers(0, W, n)
    events["y"] = rng.integers(0, H, n)
    events["p"] = rng.integers(0, 2, n)
    return events


def write_ecd(path: Path, events: np.ndarray, header: bool) -> None:
    lines = [f"{W} {H}"] if header else []
    lines += [f"{e['t'] / 1e6:.6f} {e['x']} {e['y']} {e['p']}" for e in events]
    path.write_text("\n".join(lines) + "\n")


def test_npz_round_trip_is_exact_and_leaves_the_input_alone(tmp_path: Path) -> None:
    events = random_events(1_000)
    before = events.copy()
    save_events(tmp_path / "rec.npz", events, (W, H))
    loaded, size = load_events(tmp_path / "rec.npz")
    np.testing.assert_array_equal(events, before)
    np.testing.assert_array_equal(loaded, events)
    assert loaded.dtype == EVENT_DTYPE and size == (W, H)
    empty, _ = load_events(save_path(tmp_path, "empty.npz", events[:0]))
    assert empty.size == 0


def save_path(tmp_path: Path, name: str, events: np.ndarray) -> Path:
    save_events(tmp_path / name, events, (W, H))
    return tmp_path / name


@pytest.mark.parametrize("header", [True, False])
def test_event_camera_dataset_text(tmp_path: Path, header: bool) -> None:
    events = random_events(300, seed=1)
    path = tmp_path / "events.txt"
    write_ecd(path, events, header)
    if header:
        loaded, size = load_events(path)
    else:
        with pytest.raises(EventFileError, match=r"events\.txt.*sensor_size"):
            load_events(path)
        loaded, size = load_events(path, sensor_size=(W, H))
    np.testing.assert_array_equal(loaded, events)
    assert size == (W, H)


def test_text_with_polarity_minus_one_and_a_conflicting_size(tmp_path: Path) -> None:
    path = tmp_path / "events.txt"
    path.write_text("240 180\n0.000010 3 4 -1\n0.000020 5 6 1\n")
    loaded, _ = load_events(path)
    assert loaded["p"].tolist() == [0, 1] and loaded["t"].tolist() == [10, 20]
    with pytest.raises(EventFileError, match=r"events\.txt.*\(346, 260\)"):
        load_events(path, sensor_size=(346, 260))


@pytest.mark.parametrize(
    ("body", "fault"),
    [
        ("0.000010 3 4 1\n0.000020 5 6 0\n0.00003", "malformed line 3"),
        ("0.000010 3 4 1\nabc 5 6 0\n", "malformed line 2"),
        ("0.000010 3.5 4 1\n", "coordinate"),
        ("0.000010 3 4 2\n", "polarity"),
        ("0.000020 3 4 1\n0.000010 5 6 0\n", "not sorted"),
        ("0.000010 240 4 1\n", "outside the 240 x 180 sensor"),
    ],
)
def test_bad_text_files_name_the_file_and_the_fault(tmp_path: Path, body: str, fault: str) -> None:
    path = tmp_path / "bad.txt"
    path.write_text(body)
    with pytest.raises(EventFileError, match=rf"bad\.txt.*{fault}"):
        load_events(path, sensor_size=(W, H))


def test_an_empty_text_file_holds_no_events(tmp_path: Path) -> None:
    (tmp_path / "empty.txt").write_text("")
    (tmp_path / "header.txt").write_text("240 180\n")
    events, size = load_events(tmp_path / "header.txt")
    assert events.size == 0 and events.dtype == EVENT_DTYPE and size == (W, H)
    assert load_events(tmp_path / "empty.txt", sensor_size=(W, H))[0].size == 0


def test_a_header_shifts_the_reported_line_number(tmp_path: Path) -> None:
    path = tmp_path / "bad.txt"
    path.write_text("240 180\n0.000010 3 4 1\n0.00002 5\n")
    with pytest.raises(EventFileError, match="malformed line 3"):
        load_events(path)


def write_aedat4(path: Path, events: np.ndarray, packets: int = 3) -> None:
    dv = pytest.importorskip("dv_processing")
    config = dv.io.MonoCameraWriter.EventOnlyConfig("DVXplorer_test", (W, H))
    writer = dv.io.MonoCameraWriter(str(path), config)
    for chunk in np.array_split(events, packets):
        store = dv.EventStore()
        for t, x, y, p in chunk.tolist():
            store.push_back(t, x, y, bool(p))
        writer.writeEvents(store)
    del writer  # closes the file


def test_aedat4_written_by_dv_processing_reads_back_exactly(tmp_path: Path) -> None:
    events = random_events(3_000, seed=2, t0=1_700_000_000_000_000)  # DV stamps: epoch µs
    path = tmp_path / "rec.aedat4"
    write_aedat4(path, events)
    loaded, size = load_events(path)
    np.testing.assert_array_equal(loaded, events)
    assert size == (W, H)


def test_truncated_aedat4_is_an_error_naming_the_file(tmp_path: Path) -> None:
    path = tmp_path / "rec.aedat4"
    write_aedat4(path, random_events(3_000, seed=3))
    cut = tmp_path / "cut.aedat4"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(EventFileError, match=r"cut\.aedat4.*truncated"):
        load_events(cut)
    garbage = tmp_path / "garbage.aedat4"
    garbage.write_bytes(b"not an aedat file" * 10)
    with pytest.raises(EventFileError, match=r"garbage\.aedat4"):
        load_events(garbage)


def test_bad_npz_files(tmp_path: Path) -> None:
    events = random_events(10)
    np.savez(tmp_path / "nop.npz", t=events["t"], x=events["x"], y=events["y"])
    with pytest.raises(EventFileError, match=r"nop\.npz.*missing field\(s\) p"):
        load_events(tmp_path / "nop.npz", sensor_size=(W, H))
    np.savez(tmp_path / "nosize.npz", t=events["t"], x=events["x"], y=events["y"], p=events["p"])
    with pytest.raises(EventFileError, match=r"nosize\.npz.*sensor_size"):
        load_events(tmp_path / "nosize.npz")
    assert load_events(tmp_path / "nosize.npz", sensor_size=(W, H))[1] == (W, H)
    np.savez(tmp_path / "small.npz", **{f: events[f] for f in "txyp"}, width=100, height=100)
    with pytest.raises(EventFileError, match=r"small\.npz.*outside the 100 x 100 sensor"):
        load_events(tmp_path / "small.npz")
    np.savez(tmp_path / "float.npz", **{f: events[f].astype(float) for f in "txyp"})
    with pytest.raises(EventFileError, match="not integer"):
        load_events(tmp_path / "float.npz", sensor_size=(W, H))
    (tmp_path / "cut.npz").write_bytes((tmp_path / "nosize.npz").read_bytes()[:100])
    with pytest.raises(EventFileError, match=r"cut\.npz.*truncated"):
        load_events(tmp_path / "cut.npz", sensor_size=(W, H))


def test_unknown_suffix_missing_file_and_bad_saves(tmp_path: Path) -> None:
    with pytest.raises(EventFileError, match=r"rec\.bin.*unknown event file suffix"):
        load_events(tmp_path / "rec.bin")
    with pytest.raises(EventFileError, match=r"none\.npz.*no such file"):
        load_events(tmp_path / "none.npz")
    events = random_events(10)
    with pytest.raises(EventFileError, match=r"writes \.npz"):
        save_events(tmp_path / "rec.txt", events, (W, H))
    with pytest.raises(EventFileError, match="EVENT_DTYPE"):
        save_events(tmp_path / "rec.npz", np.zeros(3), (W, H))
    with pytest.raises(EventFileError, match="not sorted"):
        save_events(tmp_path / "rec.npz", events[::-1], (W, H))
    with pytest.raises(EventFileError, match="outside"):
        save_events(tmp_path / "rec.npz", events, (10, 10))
    assert not (tmp_path / "rec.npz").exists()


def test_event_image_paints_on_red_off_blue_and_off_wins_a_shared_pixel():
    from ebvs_gym.events import OFF_COLOUR, ON_COLOUR, event_image

    events = np.array(
        [(1, 2, 1, 1), (2, 3, 1, 0), (3, 2, 1, 0), (4, 0, 2, 1)], dtype=EVENT_DTYPE
    )  # (t, x, y, p): pixel (2, 1) fires ON then OFF
    image = event_image(events, (4, 3), background=(0, 0, 0))
    assert image.shape == (3, 4, 3) and image.dtype == np.uint8
    assert tuple(image[1, 2]) == OFF_COLOUR and tuple(image[1, 3]) == OFF_COLOUR
    assert tuple(image[2, 0]) == ON_COLOUR
    assert np.count_nonzero(image.any(axis=2)) == 3
    assert (event_image(None, (4, 3)) == 255).all()
