"""The one event type of the package, and reading and writing event files.

An event stream is a 1-D numpy structured array of :data:`EVENT_DTYPE`, sorted by time:

==== ======== ===============================================
t    int64    timestamp in microseconds
x    uint16   column in pixels, 0 at the left
y    uint16   row in pixels, 0 at the top
p    int8     polarity: 1 for ON (brighter), 0 for OFF (darker)
==== ======== ===============================================

Files (:func:`load_events` dispatches on the suffix):

``.npz``
    ours (:func:`save_events`): arrays ``t, x, y, p`` as above plus ``width, height``.
``.txt``
    the Event Camera Dataset's ``events.txt``: one event per line, ``t x y p`` with ``t`` in
    seconds; an optional first line ``width height`` gives the sensor size.
``.aedat4``
    iniVation's AEDAT4 (DV), read with the ``aedat`` package; timestamps are kept as
    recorded (microseconds since the Unix epoch).
"""

from __future__ import annotations

import warnings
import zipfile
from pathlib import Path

import numpy as np

__all__ = [
    "EVENT_DTYPE",
    "OFF_COLOUR",
    "ON_COLOUR",
    "EventFileError",
    "SensorSizeUnknownError",
    "empty_events",
    "event_image",
    "load_events",
    "save_events",
]

EVENT_DTYPE = np.dtype([("t", np.int64), ("x", np.uint16), ("y", np.uint16), ("p", np.int8)])

_FIELDS = ("t", "x", "y", "p")


ON_COLOUR = (255, 80, 40)  # RGB: ON events red, OFF events blue, as in most DVS viewers
OFF_COLOUR = (40, 120, 255)


class EventFileError(ValueError):
    """An event file cannot be read or written; the message names the file and the fault."""


class SensorSizeUnknownError(EventFileError):
    """An event file that does not give its sensor size, read without one: a program says
    which of its options gives it (``ebvs-perceive --sensor-size``)."""


def event_image(
    events: np.ndarray | None,
    sensor_size: tuple[int, int],
    background: tuple[int, int, int] = (255, 255, 255),
) -> np.ndarray:
    """An RGB image (H, W, 3) uint8 of a batch of events: ON pixels red, OFF blue (an OFF
    event wins a pixel that has both), the rest ``background``; ``sensor_size`` is (W, H)."""
    width, height = sensor_size
    image = np.empty((height, width, 3), np.uint8)
    image[:] = background
    if events is not None and len(events):
        on = events["p"] == 1
        image[events["y"][on], events["x"][on]] = ON_COLOUR
        image[events["y"][~on], events["x"][~on]] = OFF_COLOUR
    return image


def empty_events() -> np.ndarray:
    """A zero-length event array."""
    return np.empty(0, dtype=EVENT_DTYPE)


def save_events(path: str | Path, events: np.ndarray, sensor_size: tuple[int, int]) -> None:
    """Write events to an ``.npz`` file that :func:`load_events` reads back exactly.

    Args:
        path: the file to write; its suffix must be ``.npz``.
        events: :data:`EVENT_DTYPE` array sorted by time (not modified).
        sensor_size: (width, height) in pixels.

    Raises:
        EventFileError: another suffix, events of another dtype, unsorted, or outside the
            sensor.
    """
    path = Path(path)
    if path.suffix != ".npz":
        raise EventFileError(f"{path}: save_events writes .npz files, not {path.suffix!r}")
    if not isinstance(events, np.ndarray) or events.dtype != EVENT_DTYPE or events.ndim != 1:
        raise EventFileError(f"{path}: events must be a 1-D EVENT_DTYPE array")
    width, height = _sensor_size(path, sensor_size)
    _check_events(path, events, width, height)
    np.savez(path, **{f: events[f] for f in _FIELDS}, width=width, height=height)


def load_events(
    path: str | Path, sensor_size: tuple[int, int] | None = None
) -> tuple[np.ndarray, tuple[int, int]]:
    """Read an event file (``.npz``, Event Camera Dataset ``.txt`` or ``.aedat4``).

    Args:
        path: the file.
        sensor_size: (width, height), needed when the file does not say (a ``.txt`` without
            its header line); when the file does say, it must agree.

    Returns:
        ``(events, (width, height))``: :data:`EVENT_DTYPE` events sorted by time.

    Raises:
        EventFileError: the file is missing, of an unknown suffix, truncated or malformed
            (the message names the line or field), its events are unsorted or outside the
            sensor, or its size disagrees with ``sensor_size``; SensorSizeUnknownError (one
            of them) where neither the file nor ``sensor_size`` gives the size.
    """
    path = Path(path)
    readers = {".npz": _read_npz, ".txt": _read_txt, ".aedat4": _read_aedat4}
    if path.suffix not in readers:
        raise EventFileError(
            f"{path}: unknown event file suffix {path.suffix!r}; known: {', '.join(readers)}"
        )
    if not path.is_file():
        raise EventFileError(f"{path}: no such file")
    given = None if sensor_size is None else _sensor_size(path, sensor_size)
    events, from_file = readers[path.suffix](path)
    if from_file is None and given is None:
        raise SensorSizeUnknownError(
            f"{path}: the file does not give the sensor size; pass sensor_size=(width, height)"
        )
    if from_file is not None and given is not None and from_file != given:
        raise EventFileError(f"{path}: the file's sensor size {from_file} != sensor_size={given}")
    width, height = from_file or given
    _check_events(path, events, width, height)
    return events, (width, height)


def _read_npz(path: Path) -> tuple[np.ndarray, tuple[int, int] | None]:
    try:
        # Opened here: np.load leaves its own handle open when the archive is corrupt.
        with path.open("rb") as file, np.load(file, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise EventFileError(f"{path}: not a readable .npz file (truncated?): {exc}") from None
    missing = [f for f in _FIELDS if f not in arrays]
    if missing:
        raise EventFileError(f"{path}: missing field(s) {', '.join(missing)}")
    lengths = {f: arrays[f].shape for f in _FIELDS}
    if len(set(lengths.values())) != 1 or arrays["t"].ndim != 1:
        raise EventFileError(f"{path}: fields t, x, y, p differ in shape: {lengths}")
    size = None
    if "width" in arrays or "height" in arrays:
        if "width" not in arrays or "height" not in arrays:
            raise EventFileError(f"{path}: has one of width/height but not the other")
        size = (int(arrays["width"]), int(arrays["height"]))
    for f in _FIELDS:
        if arrays[f].dtype.kind not in "biu":
            raise EventFileError(f"{path}: field {f} has dtype {arrays[f].dtype}, not integer")
    return _from_columns(path, *(arrays[f] for f in _FIELDS)), size


def _read_txt(path: Path) -> tuple[np.ndarray, tuple[int, int] | None]:
    with path.open() as file:
        first = file.readline().split()
    size = None
    if len(first) == 2:  # the optional "width height" header
        try:
            size = (int(first[0]), int(first[1]))
        except ValueError:
            raise EventFileError(f"{path}: line 1 is not a 'width height' header") from None
    skip = 1 if size else 0
    try:
        with warnings.catch_warnings():  # an empty file is no events, not a warning
            warnings.simplefilter("ignore", UserWarning)
            table = np.loadtxt(path, dtype=np.float64, ndmin=2, skiprows=skip)
    except ValueError:
        lines = path.read_text().splitlines()[skip:]
        line_no = _first_malformed_line(lines) + 1 + skip
        raise EventFileError(
            f"{path}: malformed line {line_no} (expected 't x y p', t in seconds; truncated?)"
        ) from None
    if table.size == 0:
        return empty_events(), size
    if table.shape[1] != 4:
        raise EventFileError(f"{path}: lines have {table.shape[1]} fields, expected 't x y p'")
    t, x, y, p = table.T
    return _from_columns(path, np.rint(t * 1e6), x, y, np.where(p == -1, 0, p)), size


def _first_malformed_line(lines: list[str]) -> int:
    """0-based index of the first line that is not 4 numbers (the error path only)."""
    for i, line in enumerate(lines):
        fields = line.split("#", 1)[0].split()
        if not fields:
            continue
        try:
            [float(f) for f in fields]
        except ValueError:
            return i
        if len(fields) != 4:
            return i
    return len(lines) - 1


def _read_aedat4(path: Path) -> tuple[np.ndarray, tuple[int, int] | None]:
    import aedat  # only needed for this format

    try:
        decoder = aedat.Decoder(str(path))
        streams = {i: s for i, s in sorted(decoder.id_to_stream().items()) if s["type"] == "events"}
        if not streams:
            raise EventFileError(f"{path}: the AEDAT4 file has no event stream")
        # A stereo file has two event streams: the first (lowest id) is read.
        stream_id, info = next(iter(streams.items()))
        packets = [
            packet["events"]
            for packet in decoder
            if packet["stream_id"] == stream_id and "events" in packet
        ]
    except RuntimeError as exc:  # the decoder's error for truncated or foreign data
        raise EventFileError(f"{path}: cannot decode AEDAT4 (truncated?): {exc}") from None
    events = np.empty(sum(p.size for p in packets), EVENT_DTYPE)
    start = 0
    for packet in packets:
        missing = [f for f in ("t", "x", "y", "on") if f not in packet.dtype.fields]
        if missing:
            raise EventFileError(f"{path}: AEDAT4 event packet misses field(s) {missing}")
        chunk = events[start : start + packet.size]
        chunk["t"] = packet["t"]
        chunk["x"] = packet["x"]
        chunk["y"] = packet["y"]
        chunk["p"] = packet["on"]
        start += packet.size
    return events, (int(info["width"]), int(info["height"]))


def _from_columns(
    path: Path, t: np.ndarray, x: np.ndarray, y: np.ndarray, p: np.ndarray
) -> np.ndarray:
    """Events from numeric columns, after checking every value fits its field."""
    limit = np.iinfo(np.uint16).max
    checks = (
        ("a coordinate that is not an integer in [0, 65535]",
         (x != np.floor(x)) | (y != np.floor(y)) | (x < 0) | (y < 0) | (x > limit) | (y > limit)),
        ("a polarity other than 0 or 1", (p != 0) & (p != 1)),
        ("a timestamp out of the int64 microsecond range", np.abs(t) > 2.0**62),
    )  # fmt: skip
    for fault, bad in checks:
        if bad.any():
            raise EventFileError(f"{path}: event {int(np.argmax(bad))} has {fault}")
    events = np.empty(len(t), EVENT_DTYPE)
    events["t"] = t
    events["x"] = x
    events["y"] = y
    events["p"] = p
    return events


def _sensor_size(path: Path, sensor_size: tuple[int, int]) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in sensor_size)
    except (TypeError, ValueError):
        raise EventFileError(
            f"{path}: sensor_size must be (width, height), got {sensor_size!r}"
        ) from None
    if not (0 < width <= 65536 and 0 < height <= 65536):
        raise EventFileError(f"{path}: sensor_size must be positive, got {sensor_size!r}")
    return width, height


def _check_events(path: Path, events: np.ndarray, width: int, height: int) -> None:
    if events.size == 0:
        return
    if np.any(np.diff(events["t"]) < 0):
        first = int(np.argmax(np.diff(events["t"]) < 0)) + 1
        raise EventFileError(f"{path}: events are not sorted by time (event {first} goes back)")
    outside = (events["x"] >= width) | (events["y"] >= height)
    if outside.any():
        i = int(np.argmax(outside))
        raise EventFileError(
            f"{path}: event {i} at (x={events['x'][i]}, y={events['y'][i]}) lies outside the "
            f"{width} x {height} sensor"
        )
