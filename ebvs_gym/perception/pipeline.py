"""The perception layers end to end: noise filter → SAE + corner detector → SACE → SAVE.

:class:`EventPipeline` is incremental and chunk-invariant: it keeps its own event-time clock and
does everything that is not per event (the centroid update, the contiguity count, the tracking
re-check, the heat-map's motion shift) at fixed instants of that clock, every
``save.update_period_us`` (10 ms), so one call with a whole stream or a thousand calls with its
pieces give the same corners, centroid, N_switch and surfaces. Between those instants, reading
``corners``, ``centroid`` or ``surfaces()`` looks at the state as of the pipeline time without
changing it.

Modes (perception owns the switch): in *detection* the corners are the heat-map's peaks; once
the centroid has been contiguous for ``tracking.start_contiguity`` updates with at least
``tracking.min_corners`` peaks, the pipeline starts *tracking* those corners by moving
average; three failed re-checks in a row revert to detection, each reversion one N_switch.
With the ``outline`` option the corners reported, and those tracking starts from, are the
corners of the newest events' outline around them, silent ones included
(`ebvs_gym.perception.outline`). With the ``grouping`` option the heat-map's peaks, wherever
they are read, are the chosen object's only (`ebvs_gym.perception.grouping`; ``set_target``
names it).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from numba import njit

from ebvs_gym.events import EVENT_DTYPE, empty_events
from ebvs_gym.perception.config import PerceptionConfig
from ebvs_gym.perception.detectors import CornerDetector, make_detector
from ebvs_gym.perception.filters import NoiseFilter
from ebvs_gym.perception.grouping import (
    TargetPrior,
    edge_image,
    edge_polarity,
    group_corners,
    judge_contrast,
    open_group_allowed,
    point_in_view,
    select_group,
    tracked_peaks,
)
from ebvs_gym.perception.heatmap import CornerHeatMap
from ebvs_gym.perception.motion import ImageMotion, compose_affine
from ebvs_gym.perception.outline import outline_corners
from ebvs_gym.perception.sae import SurfaceOfActiveEvents
from ebvs_gym.perception.save import Contiguity, SaveSurface
from ebvs_gym.perception.tracking import CheckOutcome, CornerTracker, expected_silent

__all__ = ["EventPipeline", "PerceptionFeatures"]

_INT64 = np.iinfo(np.int64)


@dataclass(frozen=True)
class PerceptionFeatures:
    """What perception extracted, at ``time_us``.

    Attributes:
        time_us: pipeline time (None before any input).
        centroid: p_voc (2,) px, the mean of the corners, or None without corners.
        centroid_valid: a centroid exists and its contiguity count reached C_th.
        corner_age_s: seconds since the latest corner event (inf if none yet).
        corners: (K, 2) object corners (x, y) px.
        tracking: corner tracking (True) or heat-map detection (False).
        contiguity: the contiguity count.
        n_switch: reversions from tracking to detection so far.
        n_corner_events: corner events so far.
        n_events: events given to the pipeline so far.
        n_filtered_events: events removed by the noise filter so far.
        desired_point: p_cc (2,) px, or None when not set.
    """

    time_us: int | None
    centroid: np.ndarray | None
    centroid_valid: bool
    corner_age_s: float
    corners: np.ndarray
    tracking: bool
    contiguity: int
    n_switch: int
    n_corner_events: int
    n_events: int
    n_filtered_events: int
    desired_point: np.ndarray | None = field(default=None)


@dataclass
class _Segment:
    """The image motion over event time [start_us, stop_us] (None: no hint)."""

    motion: ImageMotion | None
    start_us: int
    stop_us: int


@njit(cache=True, nogil=True)
def _events_ok(ts, xs, ys, ps, width, height, t_min, t_max):  # pragma: no cover - compiled
    """True when every event lies inside the sensor with polarity 0 or 1 and the times are sorted
    within [t_min, t_max]: valid input in one pass (the numpy checks name what is wrong)."""
    previous = t_min
    for i in range(ts.size):
        if ts[i] < previous or xs[i] >= width or ys[i] >= height or (ps[i] != 0 and ps[i] != 1):
            return False
        previous = ts[i]
    return previous <= t_max


def _moved(point: np.ndarray, affine: np.ndarray) -> np.ndarray:
    """``point`` (x, y) px under the (2, 3) image motion ``affine``."""
    return affine[:, :2] @ point + affine[:, 2]


class EventPipeline:
    """The paper's three layers over a sensor of ``width`` x ``height`` pixels.

    Read ``corners``, ``centroid``, ``tracking``, ``contiguity``, ``time_us``, ``features()``
    and ``surfaces()``; the counters ``n_switch``, ``n_events``, ``n_filtered_events`` and
    ``n_corner_events`` run from the last reset; ``corner_events`` holds the corner events of
    the last ``process`` call and ``recheck_log`` the (time, outcome) of every tracking check.
    The stages are attributes too (``noise_filter``, ``sae``, ``detector``, ``heatmap``,
    ``tracker``, ``contiguity_counter``, ``save_surface``), for inspection.

    Args:
        config: perception settings (defaults: the paper's).
        width, height: sensor size in pixels.

    Raises:
        TypeError: when ``config`` is not a PerceptionConfig.
        ValueError: on a sensor smaller than the eHarris patch (9 x 9).
    """

    def __init__(
        self, config: PerceptionConfig | None = None, width: int = 240, height: int = 180
    ) -> None:
        self.config = config if config is not None else PerceptionConfig()
        if not isinstance(self.config, PerceptionConfig):
            raise TypeError(f"config must be a PerceptionConfig, got {type(config).__name__}")
        if int(width) != width or int(height) != height or width < 9 or height < 9:
            raise ValueError(f"sensor size must be integers of at least 9, got {width} x {height}")
        self.width, self.height = int(width), int(height)
        cfg = self.config
        self.noise_filter = NoiseFilter(cfg.filter, self.width, self.height)
        self.sae = SurfaceOfActiveEvents(self.width, self.height)
        self.detector: CornerDetector = make_detector(cfg.detector, self.width, self.height)
        self.heatmap = CornerHeatMap(cfg.heatmap, self.width, self.height)
        self.tracker = CornerTracker(cfg.tracking)
        self.contiguity_counter = Contiguity(cfg.save.contiguity_radius_px)
        self.save_surface = SaveSurface(
            self.width, self.height, cfg.save.trail_us, cfg.save.update_period_us
        )
        self._desired: np.ndarray | None = None
        self._target: TargetPrior | None = None
        self._surfaces = np.zeros((3, self.height, self.width), dtype=np.uint8)
        self.reset()

    # -- state ---------------------------------------------------------------------------------
    def reset(self, start_us: int | None = None) -> None:
        """Forget everything; the clock starts at ``start_us`` or at the first input.

        The desired point and the target are kept (the env sets them).
        """
        for part in (
            self.noise_filter,
            self.sae,
            self.detector,
            self.heatmap,
            self.contiguity_counter,
            self.save_surface,
        ):
            part.reset()
        self.tracker.stop()
        self._time_us: int | None = None
        self._next_update_us = 0
        self._frame_us = 0  # the stored map and tracked corners are as of this time
        self._segments: list[_Segment] = []
        self._latest_motion: ImageMotion | None = None  # the last process() call's hint
        # The flows of one hint by duration (see _flow), and that hint.
        self._flows: dict[int, np.ndarray | None] = {}
        self._flows_of: ImageMotion | None = None
        self.n_switch = 0
        self.n_events = 0
        self.n_filtered_events = 0
        self.n_corner_events = 0
        self._last_corner_us: int | None = None
        self.corner_events = empty_events()
        self.recheck_log: list[tuple[int, CheckOutcome]] = []
        # The last object chosen closed: its centre (px, as of the stored frame) and size.
        self._confirmed: tuple[np.ndarray, float] | None = None
        self._cache: dict[str, object] = {}
        if start_us is not None:
            self._start(int(start_us))

    def _start(self, t_us: int) -> None:
        period = self.config.save.update_period_us
        self._time_us = t_us
        self._frame_us = t_us
        self._next_update_us = (t_us // period + 1) * period

    def set_desired_point(self, point: tuple[float, float] | np.ndarray | None) -> None:
        """p_cc in pixels, drawn in SAVE (None clears it).

        Raises:
            ValueError: when the point is not two finite numbers.
        """
        if point is None:
            self._desired = None
            return
        p = np.asarray(point, dtype=np.float64)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise ValueError(f"desired point must be two finite numbers, got {point!r}")
        self._desired = p

    def set_target(self, target: TargetPrior | None) -> None:
        """The object to keep with ``grouping.enabled``: the named shape's prior, or None for
        the group nearest the view's centre.

        Raises:
            TypeError: when ``target`` is not a TargetPrior or None.
        """
        if target is not None and not isinstance(target, TargetPrior):
            raise TypeError(f"target must be a TargetPrior or None, got {type(target).__name__}")
        self._target = target
        self._cache.clear()

    @property
    def target(self) -> TargetPrior | None:
        """The named target (`set_target`), None when none is named."""
        return self._target

    @property
    def time_us(self) -> int | None:
        """Current pipeline time (µs), None before any input."""
        return self._time_us

    @property
    def tracking(self) -> bool:
        """True while tracking corners, False while detecting them on the heat-map."""
        return self.tracker.active

    @property
    def contiguity(self) -> int:
        """The contiguity count of the centroid."""
        return self.contiguity_counter.count

    @property
    def corners(self) -> np.ndarray:
        """(K, 2) float64 object corners (x, y) px at the pipeline time; K may be 0.

        With ``outline.enabled`` and a motion hint, the corners of the newest events' outline
        around them (`ebvs_gym.perception.outline`) where it has three or more.
        """
        if "corners" not in self._cache:
            if self._time_us is None:
                corners = np.empty((0, 2))
            elif self.tracker.active:
                corners = self.tracker.corners.copy()
                pending = self._pending_affine(self._time_us)
                if pending is not None:
                    corners = corners @ pending[:, :2].T + pending[:, 2]
            else:
                corners = self._peaks(self._time_us, self._pending_affine(self._time_us))[0]
            self._cache["corners"] = self._outlined(corners, self._time_us)
        return self._cache["corners"].copy()

    @property
    def centroid(self) -> np.ndarray | None:
        """(2,) mean of the corners (paper Eq. 8), or None without corners."""
        corners = self.corners
        return corners.mean(axis=0) if len(corners) else None

    def features(self) -> PerceptionFeatures:
        """What perception extracted, at the pipeline time."""
        centroid = self.centroid
        if self._last_corner_us is None or self._time_us is None:
            age = float("inf")
        else:
            age = (self._time_us - self._last_corner_us) * 1e-6
        return PerceptionFeatures(
            time_us=self._time_us,
            centroid=centroid,
            centroid_valid=centroid is not None
            and self.contiguity >= self.config.save.contiguity_threshold,
            corner_age_s=age,
            corners=self.corners,
            tracking=self.tracking,
            contiguity=self.contiguity,
            n_switch=self.n_switch,
            n_corner_events=self.n_corner_events,
            n_events=self.n_events,
            n_filtered_events=self.n_filtered_events,
            desired_point=None if self._desired is None else self._desired.copy(),
        )

    def surfaces(self) -> np.ndarray:
        """(3, H, W) uint8: SAE time surface, SACE heat-map (0..cap → 0..255), SAVE image."""
        out = self._surfaces
        if self._time_us is None:
            out[:] = 0
            return out.copy()
        t = self._time_us
        self.sae.time_surface_u8(t, self.config.sae.time_surface_tau_us, out=out[0])
        heat = self.heatmap.image_buffer(t, self._pending_affine(t))
        cv2.convertScaleAbs(heat, dst=out[1], alpha=255.0 / self.config.heatmap.rescale_max)
        out[2] = self.save_surface.image(t, self._desired, self.corners)
        return out.copy()

    # -- processing ------------------------------------------------------------------------------
    def process(
        self, events: np.ndarray, until_us: int | None = None, motion: ImageMotion | None = None
    ) -> None:
        """Feed time-sorted events; advance the clock to ``until_us`` (or the last event).

        Args:
            events: structured array with fields t (µs), x, y, p (EVENT_DTYPE or castable),
                sorted by t, none before the pipeline time, inside the sensor.
            until_us: the time the stream is complete up to: advances the clock when a still
                camera sends nothing; at or after the last event.
            motion: the image flow over the time this call covers (None: unknown).

        Raises:
            TypeError: when events is not a structured array with t, x, y, p fields, or the
                motion is not an ImageMotion.
            ValueError: on events out of time order, before the pipeline time, outside the
                sensor, with a polarity other than 0/1, or an ``until_us`` before them.
        """
        events = self._validate(events, until_us)
        if motion is not None and not isinstance(motion, ImageMotion):
            raise TypeError(f"motion must be an ImageMotion or None, got {type(motion).__name__}")
        if self._time_us is None:
            if events.size == 0 and until_us is None:
                return
            self._start(int(events["t"][0]) if events.size else int(until_us))
        assert self._time_us is not None
        end = (
            int(until_us)
            if until_us is not None
            else (int(events["t"][-1]) if events.size else self._time_us)
        )
        self._add_segment(motion, self._time_us, end)
        self._latest_motion = motion
        self._cache.clear()
        self.n_events += events.size
        # Events before an update instant belong to it, those at or after it to the next: the
        # SAE at an update is as of its instant, whatever the chunks.
        found = []
        start = 0
        period = self.config.save.update_period_us
        while self._next_update_us <= end:
            stop = int(np.searchsorted(events["t"], self._next_update_us, side="left"))
            found.append(self._use_events(events[start:stop], motion))
            start = stop
            self._update(self._next_update_us)
            self._next_update_us += period
        found.append(self._use_events(events[start:], motion))
        self._time_us = end
        self.corner_events = np.concatenate(found) if len(found) > 1 else found[0]

    def _validate(self, events: np.ndarray, until_us: int | None) -> np.ndarray:
        if (
            isinstance(events, np.ndarray)
            and events.dtype == EVENT_DTYPE
            and events.ndim == 1
            and events.size
            and _events_ok(
                events["t"],
                events["x"],
                events["y"],
                events["p"],
                self.width,
                self.height,
                _INT64.min if self._time_us is None else self._time_us,
                _INT64.max if until_us is None else int(until_us),
            )
        ):
            return events  # valid: the checks below would find nothing
        if not isinstance(events, np.ndarray) or events.dtype.names is None:
            raise TypeError(
                "events must be a structured numpy array of EVENT_DTYPE "
                f"(fields t, x, y, p), got {type(events).__name__}"
            )
        missing = [f for f in ("t", "x", "y", "p") if f not in events.dtype.names]
        if missing:
            raise TypeError(f"events lack the field(s) {', '.join(missing)}; need t, x, y, p")
        floats = [f for f in ("t", "x", "y", "p") if events.dtype[f].kind not in "iub"]
        if floats:
            raise TypeError(
                f"event field(s) {', '.join(floats)} must be integers (t in µs), "
                f"got {', '.join(str(events.dtype[f]) for f in floats)}"
            )
        if events.ndim != 1:
            raise ValueError(f"events must be 1-D, got shape {events.shape}")
        if events.size:
            for name, size in (("x", self.width), ("y", self.height)):
                col = events[name]
                lo, hi = int(col.min()), int(col.max())
                if lo < 0 or hi >= size:
                    bad = int(np.flatnonzero((col < 0) | (col >= size))[0])
                    raise ValueError(
                        f"event {bad} has {name}={int(col[bad])} outside the "
                        f"{self.width} x {self.height} sensor (0 <= {name} < {size})"
                    )
            p = events["p"]
            if not np.all((p == 0) | (p == 1)):
                bad = int(np.flatnonzero((p != 0) & (p != 1))[0])
                raise ValueError(f"event {bad} has polarity {int(p[bad])}; must be 1 (ON) or 0")
            if events.dtype != EVENT_DTYPE:
                events = events.astype(EVENT_DTYPE)
            t = events["t"]
            if events.size > 1:
                back = np.flatnonzero(np.diff(t) < 0)
                if back.size:
                    i = int(back[0]) + 1
                    raise ValueError(
                        f"events out of time order: event {i} at t={int(t[i])} us comes after "
                        f"t={int(t[i - 1])} us; sort them by t"
                    )
            if self._time_us is not None and int(t[0]) < self._time_us:
                raise ValueError(
                    f"events out of time order: the first is at t={int(t[0])} us, before the "
                    f"pipeline time {self._time_us} us"
                )
            if until_us is not None and int(until_us) < int(t[-1]):
                raise ValueError(f"until_us={until_us} is before the last event at t={int(t[-1])}")
        else:
            events = empty_events()
        if until_us is not None and self._time_us is not None and int(until_us) < self._time_us:
            raise ValueError(f"until_us={until_us} is before the pipeline time {self._time_us} us")
        return events

    def _use_events(self, events: np.ndarray, motion: ImageMotion | None) -> np.ndarray:
        """Noise filter, SAE, corner detector, heat-map and tracking for the events between two
        update instants; returns their corner events."""
        if events.size == 0:
            return events
        # np.compress: boolean indexing copies structured records several times slower.
        kept = np.compress(self.noise_filter.apply(events), events)
        self.n_filtered_events += events.size - kept.size
        self.sae.update(kept)
        is_corner, positions = self.detector.detect(kept)
        corners = np.compress(is_corner, kept)
        if corners.size == 0:
            return corners
        xs, ys = positions[:, 0], positions[:, 1]
        if motion is not None and not motion.is_zero:
            # Back to the frame of the last shift (first order; at most one period of flow).
            dt = (corners["t"] - self._frame_us) * 1e-6
            vel = motion.velocity(positions)
            xs = xs - dt * vel[:, 0]
            ys = ys - dt * vel[:, 1]
        self.heatmap.add(xs, ys, corners["t"])
        self.tracker.update(xs, ys)
        self.n_corner_events += corners.size
        self._last_corner_us = int(corners["t"][-1])
        return corners

    # -- motion ----------------------------------------------------------------------------------
    def _add_segment(self, motion: ImageMotion | None, start_us: int, stop_us: int) -> None:
        last = self._segments[-1] if self._segments else None
        if last is not None and last.motion == motion and last.stop_us == start_us:
            last.stop_us = stop_us  # one flow over the whole span: invariant to chunking
        elif stop_us > start_us or not self._segments:
            self._segments.append(_Segment(motion, start_us, stop_us))

    def _pending_affine(self, t_us: int) -> np.ndarray | None:
        """The flow from the stored frame to ``t_us`` (None when there is none)."""
        total = None
        for seg in self._segments:
            step = self._flow(
                seg.motion, min(seg.stop_us, t_us) - max(seg.start_us, self._frame_us)
            )
            if step is not None:
                total = step if total is None else compose_affine(step, total)
        return total

    def _flow(self, motion: ImageMotion | None, dt_us: int) -> np.ndarray | None:
        """The (2, 3) flow of ``motion`` over ``dt_us`` (None: no motion), read-only.

        Memoised for the latest hint (held, so the identity test is sound): the updates of a
        step ask for the flow of the same hint over the same period ten times.
        """
        if motion is None or dt_us <= 0:
            return None
        if motion is not self._flows_of:
            self._flows_of, self._flows = motion, {}
        if dt_us not in self._flows:
            affine = None if motion.is_zero else motion.flow(dt_us * 1e-6)
            if affine is not None:
                affine.flags.writeable = False
            self._flows[dt_us] = affine
        return self._flows[dt_us]

    def _peaks(
        self,
        t_us: int,
        affine: np.ndarray | None = None,
        tracked: np.ndarray | None = None,
        remember: bool = False,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The heat-map's peaks at ``t_us`` and their values; with ``grouping.enabled`` only
        the chosen object's (`ebvs_gym.perception.grouping`), none when none is chosen; given
        the ``tracked`` corners (a re-check), the group of the peaks about them is the one
        candidate (`tracked_peaks`), kept if it passes as the target. ``remember`` (the
        updates, not the reads between them): a group chosen closed confirms its object
        (``grouping.confirm_margin_px``)."""
        cfg = self.config.grouping
        if not cfg.enabled:
            return self.heatmap.peaks(t_us, affine)
        threshold = cfg.peak_threshold_share * self.config.heatmap.peak_threshold
        peaks, values = self.heatmap.peaks(t_us, affine, threshold)
        if len(peaks) == 0:
            return peaks, values
        together = None if tracked is None else tracked_peaks(peaks, tracked, cfg.tracked_margin_px)
        edges = edge_image(self.sae.latest, self._last_corner_us, self._edge_window_us(peaks))
        groups = group_corners(peaks, edges, cfg, values, together)
        if together is not None:  # the tracked object's group is the one candidate
            groups = [g for g in groups if together[g.index].any()]
        motion = self._latest_motion
        named_shade = cfg.strict_target and self._target is not None and self._target.contrast
        if groups and named_shade and motion is not None:  # no hint: contrast not known
            polarity = edge_polarity(self.sae.per_polarity[1], self.sae.per_polarity[0], edges)
            groups = judge_contrast(groups, polarity, motion, cfg.min_contrast_votes)
        if cfg.strict_target and self._target is not None and cfg.confirm_margin_px > 0:
            reach = self._target.size_px_range[1] * (1 + cfg.size_tolerance) + cfg.confirm_margin_px
            confirmed = self._confirmed
            if confirmed is not None and affine is not None:  # a read: the motion since
                confirmed = (_moved(confirmed[0], affine), confirmed[1])
            groups = [
                g
                for g in groups
                if g.closed
                or open_group_allowed(
                    g, (self.width, self.height), reach, confirmed, cfg.tracked_margin_px
                )
            ]
        chosen = select_group(
            groups,
            ((self.width - 1) / 2, (self.height - 1) / 2),
            self._target,
            reject_open=cfg.reject_open,
            size_tolerance=cfg.size_tolerance,
            max_extra_corners=cfg.max_extra_corners,
            strict_target=cfg.strict_target,
            vertex_radius_px=self._vertex_radius_px(),
            min_explained=cfg.strict_min_explained,
            max_angle_error_deg=cfg.max_angle_error_deg,
            max_closed_angle_error_deg=cfg.max_closed_angle_error_deg,
            max_spare_offset=cfg.max_spare_offset_share,
            max_contrast_disagreement=cfg.max_contrast_disagreement,
        )
        if chosen is None:
            return peaks[:0], values[:0]
        if remember and chosen.closed and cfg.confirm_margin_px > 0:
            self._confirmed = (chosen.centre.copy(), chosen.size_px)
        return chosen.corners, values[chosen.index]

    def _vertex_radius_px(self) -> float:
        """Corners nearer than this are one vertex of the named target (none: 0)."""
        if self._target is None:
            return 0.0
        return self.config.grouping.vertex_share * self._target.size_px_range[0]

    def _edge_window_us(self, peaks: np.ndarray) -> float:
        """How far back from the latest corner event the grouping's edges reach: a few pixels
        of the latest hint's motion at ``peaks``, the fixed window without a hint."""
        cfg, motion = self.config.grouping, self._latest_motion
        if motion is None:
            return cfg.edge_window_us
        speed = float(np.hypot(*motion.velocity(peaks).T).max())
        return min(cfg.max_edge_window_us, 1e6 * cfg.edge_window_px / max(speed, 1e-9))

    def _outlined(self, corners: np.ndarray, t_us: int) -> np.ndarray:
        """The corners of the newest events' outline around ``corners`` at ``t_us`` where it
        has three or more, silent corners included (``outline.enabled`` with a motion hint);
        else ``corners``."""
        outline = self.config.outline
        if not outline.enabled or self._latest_motion is None:
            return corners
        found = outline_corners(self.sae.latest, t_us, self._latest_motion, corners, outline)
        return found if len(found) >= 3 else corners

    def _unreliable(self, points: np.ndarray) -> np.ndarray | None:
        """The corners the latest hint's motion is expected to silence (velocity-aware
        tracking); None when it is off or there is no hint."""
        motion, cfg = self._latest_motion, self.config.tracking
        if not cfg.velocity_aware or motion is None:
            return None
        velocities = motion.velocity(points)
        return expected_silent(points, velocities, cfg.silent_across_cos, cfg.silent_behind_cos)

    def _hint_speed(self, points: np.ndarray) -> float | None:
        """Largest image speed at ``points`` from the hint of the latest segment, if any."""
        motion = self._segments[-1].motion if self._segments else None
        if motion is None or len(points) == 0:
            return None
        return float(np.max(np.hypot(*motion.velocity(points).T)))

    # -- the fixed-cadence update ------------------------------------------------------------------
    def _update(self, t_us: int) -> None:
        """The centroid update at instant ``t_us``: shift, re-check, contiguity, SAVE, switch."""
        affine = self._pending_affine(t_us)
        if affine is not None:
            self.heatmap.shift(t_us, affine)
            self.tracker.transform(affine)
            if self._confirmed is not None:
                self._confirmed = (_moved(self._confirmed[0], affine), self._confirmed[1])
        view = (self.width, self.height)
        if self._confirmed is not None and not point_in_view(self._confirmed[0], view):
            self._confirmed = None  # the confirmed object left the view
        self._frame_us = t_us
        self._segments = [s for s in self._segments if s.stop_us > t_us]
        for seg in self._segments:
            seg.start_us = max(seg.start_us, t_us)
        cfg = self.config
        tracker = self.tracker
        checked = None  # the peaks a re-check read: a reversion detects on them
        if tracker.active and t_us >= tracker.next_check_us:
            tracker.next_check_us += cfg.tracking.recheck_period_us
            checked = self._peaks(t_us, tracked=tracker.corners, remember=True)
            unreliable = self._unreliable(tracker.corners)
            outcome = tracker.check(*checked, self._hint_speed(tracker.corners), unreliable)
            self.recheck_log.append((t_us, outcome))
            if tracker.lost:
                tracker.stop()
                self.n_switch += 1
                self.contiguity_counter.reset()
        peaks = None
        if tracker.active:
            corners = tracker.corners
        else:
            peaks = (self._peaks(t_us, remember=True) if checked is None else checked)[0]
            corners = peaks
        centroid = corners.mean(axis=0) if len(corners) else None
        count = self.contiguity_counter.update(centroid, affine)
        if centroid is not None:
            self.save_surface.add(t_us, centroid)
        if (
            peaks is not None
            and cfg.tracking.enabled
            and count >= cfg.tracking.start_contiguity
            and len(peaks) >= cfg.tracking.min_corners
        ):
            tracker.start(self._outlined(peaks, t_us), t_us)
