"""Synthetic event streams with known geometry: test and benchmark a detector or a pipeline
against corners known exactly (the package's own tests and benchmarks use them).

Analytic polygons are rendered supersampled (8 x 8 sub-pixels per pixel, filled with
``cv2.fillPoly`` on the fine grid, then area-averaged), moved along known trajectories
(translation and rotation), and turned into events *exactly* by log-intensity threshold
crossings between consecutive frames: a pixel whose log intensity rises by k·C fires k ON events
at the linearly interpolated crossing times, and its reference level moves by k·C. Shot noise
and hot pixels can be added. Nothing here depends on the camera package.

Pixel convention: OpenCV's (x right, y down), pixel (i, j) centred on the integer point
(x=j, y=i) and covering [j - 0.5, j + 0.5] x [i - 0.5, i + 0.5].
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import cv2
import numpy as np

from ebvs_gym.camera.config import DVSConfig
from ebvs_gym.events import EVENT_DTYPE
from ebvs_gym.geometry import regular_polygon
from ebvs_gym.perception import ImageMotion

__all__ = [
    "BALANCED_DIRECTIONS_DEG",
    "SHAPES",
    "Trajectory",
    "add_noise",
    "assert_events_in_step",
    "chunks",
    "frame_for_log",
    "image_motion",
    "polygon_case",
    "polygon_events",
    "regular_polygon",
    "render_polygons",
    "scene_events",
    "stroke_polygon",
    "texture_strokes",
]

SHAPES = {"triangle": 3, "square": 4, "pentagon": 5}
# Directions of translation for the accuracy cases, for the templates of ``polygon_case``:
# no edge near parallel to the motion, so every corner fires about as many corner events
# (the weakest at least half the strongest); parallel edges are tested apart.
BALANCED_DIRECTIONS_DEG = {"triangle": 72.0, "square": 66.0, "pentagon": 48.0}
_SHIFT = 4  # fractional bits of the fine-grid polygon vertices given to cv2.fillPoly


@dataclass(frozen=True)
class Trajectory:
    """A rigid motion in the image, piecewise constant: the centre moves, the shape turns.

    Attributes:
        center_px: centre at t = 0, (x, y) px.
        velocity_px_per_s: image velocity of the centre (vx, vy) from t = 0.
        omega_rad_per_s: rotation rate about the centre from t = 0 (positive turns x toward y).
        phases: later changes of motion, (start_s, (vx, vy), omega) each, in time order; a phase
            with zero velocity and rate stops the shape.
    """

    center_px: tuple[float, float]
    velocity_px_per_s: tuple[float, float] = (0.0, 0.0)
    omega_rad_per_s: float = 0.0
    phases: tuple[tuple[float, tuple[float, float], float], ...] = ()

    def _segments(self) -> list[tuple[float, np.ndarray, float]]:
        return [(0.0, np.asarray(self.velocity_px_per_s, float), self.omega_rad_per_s)] + [
            (float(t), np.asarray(v, float), float(w)) for t, v, w in self.phases
        ]

    def pose(self, t_s: float) -> tuple[np.ndarray, float]:
        """Centre (2,) and rotation angle at time ``t_s``."""
        centre = np.asarray(self.center_px, dtype=np.float64).copy()
        angle = 0.0
        segs = self._segments()
        for (t0, v, w), nxt in zip(segs, [*segs[1:], (np.inf, None, None)], strict=True):
            dt = min(t_s, nxt[0]) - t0
            if dt <= 0:
                break
            centre += dt * v
            angle += dt * w
        return centre, angle

    def motion_at(self, t_s: float) -> tuple[np.ndarray, float, np.ndarray]:
        """Velocity (2,), rotation rate and centre (2,) at time ``t_s``: the image flow there is
        u̇ = v + ω (-(y - c_y), x - c_x)."""
        v, w = self._segments()[0][1:]
        for t0, v1, w1 in self._segments()[1:]:
            if t0 <= t_s:
                v, w = v1, w1
        return v, w, self.pose(t_s)[0]

    def vertices(self, template: np.ndarray, t_s: float) -> np.ndarray:
        """The template's vertices (n, 2) at time ``t_s``."""
        centre, a = self.pose(t_s)
        rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        return template @ rot.T + centre

    def max_speed_px_per_s(self, template: np.ndarray) -> float:
        """Largest speed of any vertex over all phases."""
        radius = float(np.max(np.hypot(template[:, 0], template[:, 1])))
        return max(float(np.hypot(*v)) + abs(w) * radius for _, v, w in self._segments())


def render_polygons(
    polygons: list[np.ndarray],
    width: int,
    height: int,
    *,
    foreground: float = 0.2,
    background: float = 0.8,
    supersample: int = 8,
    roi: tuple[int, int, int, int] | None = None,
) -> np.ndarray:
    """Linear intensity image (H, W) float32 of filled polygons over a uniform background.

    Args:
        polygons: vertex arrays (n, 2) in pixels.
        width, height: image size.
        foreground, background: intensities of the polygons and of the background.
        supersample: sub-pixels per pixel along each axis.
        roi: (x0, y0, x1, y1) region to render exactly (exclusive ends); outside it the image
            is background. None renders the whole image.

    Returns:
        The image; each pixel holds the area fraction covered, blended between the two levels.
    """
    x0, y0, x1, y1 = roi if roi is not None else (0, 0, width, height)
    image = np.full((height, width), background, dtype=np.float32)
    if x1 <= x0 or y1 <= y0:
        return image
    s = supersample
    fine = np.zeros(((y1 - y0) * s, (x1 - x0) * s), dtype=np.uint8)
    # Fine pixel j has its centre at coarse coordinate (j + 0.5) / s - 0.5.
    pts = [
        np.round((((p - (x0, y0)) + 0.5) * s - 0.5) * (1 << _SHIFT)).astype(np.int32)
        for p in polygons
    ]
    cv2.fillPoly(fine, pts, 255, lineType=cv2.LINE_8, shift=_SHIFT)
    coverage = fine.reshape(y1 - y0, s, x1 - x0, s).mean(axis=(1, 3), dtype=np.float32) / 255.0
    image[y0:y1, x0:x1] = background + (foreground - background) * coverage
    return image


def _bbox(points: np.ndarray, width: int, height: int, margin: int = 2) -> tuple[int, ...]:
    lo = np.floor(points.min(axis=0)).astype(int) - margin
    hi = np.ceil(points.max(axis=0)).astype(int) + margin + 1
    return (max(lo[0], 0), max(lo[1], 0), min(hi[0], width), min(hi[1], height))


def _union(a: tuple[int, ...], b: tuple[int, ...]) -> tuple[int, int, int, int]:
    return (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))


def _crossings(
    l_prev: np.ndarray, l_next: np.ndarray, l_ref: np.ndarray, threshold: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Threshold crossings of the pixels between two log frames (flat arrays).

    Returns the pixel index, polarity and time fraction in (0, 1] of each crossing, and the
    new reference levels.
    """
    up = np.floor((l_next - l_ref) / threshold).astype(np.int64)
    down = np.floor((l_ref - l_next) / threshold).astype(np.int64)
    n_on = np.maximum(up, 0)
    n_off = np.maximum(down, 0)
    counts = n_on + n_off
    pix = np.repeat(np.arange(l_ref.size), counts)
    k = np.arange(pix.size) - np.repeat(np.cumsum(counts) - counts, counts) + 1
    on = np.repeat(n_on > 0, counts)
    level = l_ref[pix] + np.where(on, k, -k) * threshold
    span = l_next[pix] - l_prev[pix]
    frac = (level - l_prev[pix]) / span
    new_ref = l_ref + (n_on - n_off) * threshold
    return pix, on.astype(np.int8), np.clip(frac, 0.0, 1.0), new_ref


def polygon_events(
    templates: list[np.ndarray] | np.ndarray,
    trajectories: list[Trajectory] | Trajectory,
    duration_s: float,
    *,
    width: int = 240,
    height: int = 180,
    contrast_threshold: float = 0.2,
    foreground: float = 0.2,
    background: float = 0.8,
    max_step_px: float = 0.2,
    log_eps: float = 1e-3,
    t0_us: int = 0,
) -> np.ndarray:
    """Exact events of polygons moving along trajectories, sorted by time.

    Frames are rendered every ``dt`` so that no vertex moves more than ``max_step_px`` between
    two frames; the intensity is taken as linear in time between frames.

    Args:
        templates: one vertex template (n, 2) per polygon, about the polygon's centre.
        trajectories: one trajectory per polygon.
        duration_s: length of the stream.
        width, height: sensor size.
        contrast_threshold: C, the log-intensity step of one event (ON and OFF).
        foreground, background: linear intensities of the polygons and of the background.
        max_step_px: largest vertex displacement between two frames.
        log_eps: L = log(I + eps).
        t0_us: time of the first frame.

    Returns:
        Events of EVENT_DTYPE with t in (t0_us, t0_us + duration].
    """
    if isinstance(templates, np.ndarray):
        templates = [templates]
    if isinstance(trajectories, Trajectory):
        trajectories = [trajectories]
    if len(templates) != len(trajectories):
        raise ValueError(f"{len(templates)} templates but {len(trajectories)} trajectories")
    speed = max(tr.max_speed_px_per_s(tp) for tp, tr in zip(templates, trajectories, strict=True))
    dt_us = int(max(1, min(10_000, 1e6 * max_step_px / max(speed, 1e-9))))
    n_frames = int(np.ceil(duration_s * 1e6 / dt_us))
    times = t0_us + np.minimum(np.arange(n_frames + 1) * dt_us, round(duration_s * 1e6))

    def polys(t_us: int) -> list[np.ndarray]:
        t_s = (t_us - t0_us) * 1e-6
        return [tr.vertices(tp, t_s) for tp, tr in zip(templates, trajectories, strict=True)]

    def roi_of(ps: list[np.ndarray]) -> tuple[int, int, int, int]:
        return _bbox(np.concatenate(ps), width, height)

    kw = {"foreground": foreground, "background": background}
    prev_polys = polys(int(times[0]))
    prev_roi = roi_of(prev_polys)
    l_frame = np.log(render_polygons(prev_polys, width, height, roi=prev_roi, **kw) + log_eps)
    l_frame = l_frame.astype(np.float64)
    l_ref = l_frame.copy()
    out = []
    for t_a, t_b in itertools.pairwise(times):
        cur_polys = polys(int(t_b))
        cur_roi = roi_of(cur_polys)
        x0, y0, x1, y1 = _union(prev_roi, cur_roi)
        prev_roi = cur_roi
        if t_b - t_a <= 0:
            continue
        img = render_polygons(cur_polys, width, height, roi=(x0, y0, x1, y1), **kw)
        l_next = np.log(img[y0:y1, x0:x1].astype(np.float64) + log_eps)
        l_prev = l_frame[y0:y1, x0:x1]
        ref = l_ref[y0:y1, x0:x1]
        pix, pol, frac, new_ref = _crossings(
            l_prev.ravel(), l_next.ravel(), ref.ravel(), contrast_threshold
        )
        l_ref[y0:y1, x0:x1] = new_ref.reshape(ref.shape)
        l_frame[y0:y1, x0:x1] = l_next
        if pix.size:
            ev = np.empty(pix.size, dtype=EVENT_DTYPE)
            t = np.rint(t_a + frac * (t_b - t_a)).astype(np.int64)
            ev["t"] = np.clip(t, t_a + 1, t_b)
            ev["x"] = x0 + pix % (x1 - x0)
            ev["y"] = y0 + pix // (x1 - x0)
            ev["p"] = pol
            out.append(ev[np.argsort(ev["t"], kind="stable")])
    if not out:
        return np.empty(0, dtype=EVENT_DTYPE)
    return np.concatenate(out)


def scene_events(
    polygons: list[np.ndarray],
    velocity_px_per_s: tuple[float, float],
    duration_s: float,
    **kwargs,
) -> np.ndarray:
    """Exact events of a still scene under a translating camera: the ``polygons`` (absolute
    vertices (n, 2) px, where they are at mid-stream) all move with one image velocity.

    Keyword arguments go to `polygon_events`.
    """
    v = np.asarray(velocity_px_per_s, dtype=np.float64)
    centres = [np.asarray(p, dtype=np.float64).mean(axis=0) for p in polygons]
    return polygon_events(
        [np.asarray(p, dtype=np.float64) - c for p, c in zip(polygons, centres, strict=True)],
        [Trajectory(tuple(c - 0.5 * duration_s * v), tuple(v)) for c in centres],
        duration_s,
        **kwargs,
    )


def stroke_polygon(polyline: np.ndarray, width_px: float) -> np.ndarray:
    """The outline (2m, 2) of an open polyline (m, 2) drawn ``width_px`` wide (mitred joints):
    a texture's line, whose bends and ends fire corners but whose corners close no outline."""
    points = np.asarray(polyline, dtype=np.float64)
    step = np.diff(points, axis=0)
    normal = np.column_stack([-step[:, 1], step[:, 0]]) / np.hypot(*step.T)[:, None]
    # The joints' mitre: the mean of the two segments' normals, lengthened to keep the width.
    at = np.vstack([normal[:1], normal[:-1] + normal[1:], normal[-1:]])
    at /= (at * np.vstack([normal[:1], normal])).sum(axis=1)[:, None]
    side = 0.5 * width_px * at
    return np.vstack([points + side, (points - side)[::-1]])


def texture_strokes(
    rng: np.random.Generator,
    count: int,
    *,
    width: int = 240,
    height: int = 180,
    segment_px: tuple[float, float] = (12.0, 24.0),
    turn_deg: tuple[float, float] = (50.0, 80.0),
    segments: int = 3,
    width_px: float = 3.0,
    avoid: list[np.ndarray] = (),
    clearance_px: float = 15.0,
) -> list[np.ndarray]:
    """``count`` random zigzag strokes (`stroke_polygon`) inside the image: a textured table's
    scattered marks, none within ``clearance_px`` of the polygons in ``avoid`` or of another.

    Each stroke has ``segments`` segments of lengths drawn in ``segment_px``, turning by an
    angle drawn in ``turn_deg`` alternately left and right.
    """
    strokes: list[np.ndarray] = []
    avoid = list(avoid)
    for _ in range(1000 * count):
        if len(strokes) == count:
            break
        heading = rng.uniform(-np.pi, np.pi)
        points = [rng.uniform((0.0, 0.0), (width, height))]
        for k in range(segments):
            if k:
                heading += (-1) ** k * np.deg2rad(rng.uniform(*turn_deg))
            step = rng.uniform(*segment_px) * np.array([np.cos(heading), np.sin(heading)])
            points.append(points[-1] + step)
        stroke = stroke_polygon(np.array(points), width_px)
        inside = np.all((stroke >= width_px) & (stroke <= (width - width_px, height - width_px)))
        if inside and all(
            cv2.pointPolygonTest(p.astype(np.float32), tuple(map(float, q)), True) < -clearance_px
            for p in avoid
            for q in stroke
        ):
            strokes.append(stroke)
            avoid.append(stroke)
    else:
        raise ValueError(f"no room for {count} strokes {clearance_px} px apart")
    return strokes


def add_noise(
    events: np.ndarray,
    rng: np.random.Generator,
    *,
    width: int = 240,
    height: int = 180,
    t_range_us: tuple[int, int] | None = None,
    shot_rate_hz: float = 0.0,
    hot_pixels: np.ndarray | None = None,
    hot_rate_hz: float = 100.0,
) -> np.ndarray:
    """Events merged with shot noise (Poisson per pixel, random polarity) and hot pixels.

    Args:
        events: the clean stream, sorted.
        rng: source of randomness.
        width, height: sensor size.
        t_range_us: (start, end] of the noise; default the span of ``events``.
        shot_rate_hz: shot-noise events per second per pixel (v2e "noisy": 5 Hz).
        hot_pixels: (k, 2) int (x, y) pixels that fire ON events at ``hot_rate_hz`` (Poisson).
        hot_rate_hz: rate of each hot pixel.

    Returns:
        The merged stream, sorted by time (stable: clean events first on ties).
    """
    lo, hi = t_range_us if t_range_us is not None else (int(events["t"][0]), int(events["t"][-1]))
    span_s = (hi - lo) * 1e-6
    parts = [events]
    n_shot = rng.poisson(shot_rate_hz * width * height * span_s)
    if n_shot:
        shot = np.empty(n_shot, dtype=EVENT_DTYPE)
        shot["t"] = rng.integers(lo + 1, hi + 1, n_shot)
        shot["x"] = rng.integers(0, width, n_shot)
        shot["y"] = rng.integers(0, height, n_shot)
        shot["p"] = rng.integers(0, 2, n_shot)
        parts.append(shot)
    if hot_pixels is not None and len(hot_pixels):
        for x, y in np.asarray(hot_pixels, dtype=np.int64):
            n = rng.poisson(hot_rate_hz * span_s)
            hot = np.empty(n, dtype=EVENT_DTYPE)
            hot["t"] = rng.integers(lo + 1, hi + 1, n)
            hot["x"], hot["y"], hot["p"] = x, y, 1
            parts.append(hot)
    merged = np.concatenate(parts)
    return merged[np.argsort(merged["t"], kind="stable")]


def polygon_case(
    shape: str,
    motion: str,
    speed_px_per_s: float = 50.0,
    radius_px: float = 30.0,
    center_px: tuple[float, float] = (120.0, 90.0),
) -> tuple[np.ndarray, Trajectory, float]:
    """A test case: the template, its trajectory and the stream's length (s).

    ``motion`` is ``"translation"`` (across ``center_px``, by default the image centre, at
    ``speed_px_per_s`` along the shape's balanced direction, 1.5 s) or ``"rotation"`` (reach,
    then align: 0.5 s of translation at 40 px/s ending at ``center_px``, then turning in place
    with vertex speed ``speed_px_per_s``, 2 s).
    """
    template = regular_polygon(SHAPES[shape], radius_px, 0.3)
    a = np.deg2rad(BALANCED_DIRECTIONS_DEG[shape])
    direction = np.array([np.cos(a), np.sin(a)])
    if motion == "translation":
        duration, v = 1.5, speed_px_per_s * direction
        return (
            template,
            Trajectory(tuple(np.array(center_px) - 0.5 * duration * v), tuple(v)),
            duration,
        )
    if motion == "rotation":
        v = 40.0 * direction
        omega = speed_px_per_s / radius_px
        return (
            template,
            Trajectory(
                tuple(np.array(center_px) - 0.5 * v),
                tuple(v),
                phases=((0.5, (0.0, 0.0), omega),),
            ),
            2.0,
        )
    raise ValueError(f"motion must be translation or rotation, got {motion!r}")


def image_motion(trajectory: Trajectory, t_s: float) -> ImageMotion:
    """The exact image-motion hint of a trajectory at time ``t_s``."""
    v, w, c = trajectory.motion_at(t_s)
    return ImageMotion(tuple(v), ((0.0, -w), (w, 0.0)), tuple(c))


def chunks(events: np.ndarray, chunk_us: int, end_us: int):
    """Yield (events in (t - chunk_us, t], t) for t = chunk_us, 2 chunk_us, ... end_us."""
    for t in range(chunk_us, end_us + 1, chunk_us):
        lo, hi = np.searchsorted(events["t"], [t - chunk_us, t], side="right")
        yield events[lo:hi], t


def frame_for_log(log_intensity: np.ndarray, config: DVSConfig | None = None) -> np.ndarray:
    """The float32 frame whose (logarithmic, above the knee) response is ``log_intensity``:
    ``ebvs_gym.camera.log_response``'s inverse there, for frames of known log changes."""
    config = config or DVSConfig()
    intensity = np.exp(np.asarray(log_intensity, np.float64)) - config.log_eps
    if intensity.min() < config.linlog_intensity or intensity.max() > 1.0:
        raise ValueError("log_intensity reaches below the lin-log knee or above full scale")
    return intensity.astype(np.float32)


def assert_events_in_step(events: np.ndarray, t_prev: int, t_cur: int) -> None:
    """Assert the events of one step: the event dtype, in time order, all in (t_prev, t_cur]."""
    assert events.dtype == EVENT_DTYPE
    assert np.all(np.diff(events["t"]) >= 0)
    if events.size:
        assert events["t"].min() > t_prev and events["t"].max() <= t_cur
