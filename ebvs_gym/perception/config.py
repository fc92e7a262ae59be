"""Configuration of the perception layers, one frozen dataclass per stage.

Defaults are the paper's values (its Section II); where the paper is
silent the authors' ROS implementation ("impl") or our own choice ("ours") is cited.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ebvs_gym.config import Config, ConfigError, bounds

# Each shipped detector's settings live in its module, beside it, so that the registry of
# detectors (which imports them) needs nothing of this module, and this module can ask it
# which names are registered.
from ebvs_gym.perception.detectors import detector_names
from ebvs_gym.perception.eharris import EHarrisConfig
from ebvs_gym.perception.luvharris import LuvHarrisConfig

__all__ = [
    "DetectorConfig",
    "EHarrisConfig",
    "FilterConfig",
    "GroupingConfig",
    "HeatMapConfig",
    "LuvHarrisConfig",
    "OutlineConfig",
    "PerceptionConfig",
    "SaeConfig",
    "SaveConfig",
    "TrackingConfig",
]


@dataclass(frozen=True)
class FilterConfig(Config):
    """The noise filter ahead of every other stage (on by default).

    Attributes:
        enabled: run the filter at all.
        support_window_us: background-activity filter: an event passes only if at least
            ``min_support`` pixels of its 3 x 3 neighbourhood (itself included) fired an event
            of its polarity within this window before it (ours, tuned on v2e's noisy shot rate
            of 5 Hz per pixel).
        min_support: pixels that must have fired within the window (ours).
        hot_pixel_rate_hz: a pixel that fires faster than this over the current or the previous
            window of ``hot_pixel_window_us`` is masked as hot (ours; the camera model's hot
            pixels fire at 100 Hz, an edge sweeping past a pixel about 7 events).
        hot_pixel_window_us: length of those windows (ours).
        hot_pixels: pixels (x, y) masked from the start, e.g. a real sensor's known hot pixels.
    """

    enabled: bool = True
    support_window_us: int = field(default=20_000, metadata=bounds(1, 1_000_000))
    min_support: int = field(default=3, metadata=bounds(1, 9))
    hot_pixel_rate_hz: float = field(default=50.0, metadata=bounds(0.1, 1e6))
    hot_pixel_window_us: int = field(default=1_000_000, metadata=bounds(1_000, 100_000_000))
    hot_pixels: tuple[tuple[int, int], ...] = ()

    def __post_init__(self) -> None:
        super().__post_init__()
        for i, (x, y) in enumerate(self.hot_pixels):
            if x < 0 or y < 0:
                raise ConfigError(f"FilterConfig.hot_pixels[{i}]=({x}, {y}) is negative")


@dataclass(frozen=True)
class SaeConfig(Config):
    """The surface of active events and its time-surface image.

    Attributes:
        time_surface_tau_us: decay constant of the observed time surface
            exp(-(t - SAE)/tau) (ours: the paper renders 30 ms event frames, Fig. 5).
    """

    time_surface_tau_us: int = field(default=30_000, metadata=bounds(1, 10_000_000))


@dataclass(frozen=True)
class DetectorConfig(Config):
    """Which corner detector runs on the SAE, and the settings of each.

    Attributes:
        name: ``"eharris"`` (the paper's), ``"luvharris"`` (faster, ours from the literature)
            or a detector registered with `ebvs_gym.perception.detectors.register_detector`.
        eharris: settings of eHarris.
        luvharris: settings of luvHarris.
    """

    name: str = "eharris"
    eharris: EHarrisConfig = field(default_factory=EHarrisConfig)
    luvharris: LuvHarrisConfig = field(default_factory=LuvHarrisConfig)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.name not in detector_names():
            raise ConfigError(
                f"DetectorConfig.name={self.name!r} is not one of {', '.join(detector_names())} "
                "(ebvs_gym.perception.detectors.register_detector adds one)"
            )


@dataclass(frozen=True)
class HeatMapConfig(Config):
    """SACE: the corner heat-map (paper Eqs. 6-7).

    Attributes:
        alpha: weight of one corner event's Gaussian splat (paper/impl 0.15).
        sigma_sq_px2: variance of the splat (impl 10 px^2).
        window_radius_px: the splat covers +-this many pixels (impl 15).
        decay_rate_per_s: H <- exp(-r dt) H (impl ``time_decay_factor`` 0.6).
        rescale_max: when the map's maximum exceeds this, the map is scaled so that its maximum
            equals it (impl 2.8).
        peak_window_px: side of the dilation kernel that finds local maxima (paper 10).
        peak_threshold: peaks must reach this (paper 0.7; impl 0.65).
        subpixel: refine each peak by a quadratic fit of its 3 x 3 neighbourhood (ours; the
            paper uses the integer pixel).
    """

    alpha: float = field(default=0.15, metadata=bounds(1e-6, 100.0))
    sigma_sq_px2: float = field(default=10.0, metadata=bounds(0.1, 1000.0))
    window_radius_px: int = field(default=15, metadata=bounds(1, 64))
    decay_rate_per_s: float = field(default=0.6, metadata=bounds(0.0, 1000.0))
    rescale_max: float = field(default=2.8, metadata=bounds(1e-3, 1e6))
    peak_window_px: int = field(default=10, metadata=bounds(3, 64))
    peak_threshold: float = field(default=0.7, metadata=bounds(1e-6, 1e6))
    subpixel: bool = True


@dataclass(frozen=True)
class TrackingConfig(Config):
    """Corner tracking by moving average and its periodic re-check (paper Eq. 11, Sec. II-C).

    Attributes:
        enabled: switch to tracking at all (False: heat-map detection only; ours).
        update_weight: p <- (1 - w) p + w p_hc for the nearest corner (paper w = 0.1).
        gate_px: corner events farther than this from every tracked corner update none (ours;
            impl gates by a Gaussian likelihood).
        min_corners: heat-map peaks needed to start tracking (ours: a polygon has three).
        start_contiguity: tracking starts once the contiguity count reaches this (ours: 20
            updates, 0.2 s of a steady centroid: while the heat-map builds up, corners with fewer
            events than the others cross the peak threshold later, and a corner missed at the
            start costs a reversion; impl waits a fixed 2-6 s in detection instead).
        recheck_period_us: tracking is checked against fresh heat-map peaks this often
            (paper 0.3 s).
        recheck_threshold_px: a check fails when the tracked and detected corner sets differ by
            more than this: a tracked corner with no peak this near, or a strong peak (see
            ``recheck_peak_fraction``) with no tracked corner this near (ours: 15 px; the paper's
            implementation 10-30).
        recheck_peak_fraction: a peak that no tracked corner is near fails the check only when
            it reaches this fraction of the strongest peak (ours: near the pivot of a rotating
            edge, where its two halves fire opposite polarities, eHarris sees line ends and
            makes weaker spurious peaks; a corner coming into view grows as strong as the
            others).
        recheck_speed_gain_s: the threshold grows by image speed times this (ours: the lags of
            the peaks and of the moving average grow with speed when no hint removes them).
        min_check_corner_events: a check with fewer corner events since the previous one is
            skipped, neither passed nor failed (ours).
        min_corner_updates: a check also fails when a tracked corner was moved by fewer corner
            events than this since the previous one while the check had enough evidence (ours:
            a corner that no longer fires events is lost, or was never one).
        max_failed_checks: this many failed checks in a row revert to detection: one N_switch
            (3).
        velocity_aware: judge each tracked corner by whether the current image motion keeps
            it firing (`ebvs_gym.perception.tracking.expected_silent`, the paper's proposed
            remedy): a corner the motion is expected to silence fails no check, and a strong
            peak outside the tracked corners' polygon joins them, a vertex come into view or
            out of silence, instead of failing it (ours, off: the paper's behaviour).
        silent_across_cos: a corner heading across the motion, |cos| below this between its
            velocity and the direction it points in, is expected to be silent (ours: 0.35,
            about 70-110 degrees, from the measurements).
        silent_behind_cos: so is one trailing straight behind, cos below this (ours: -0.85,
            within about 30 degrees).
    """

    enabled: bool = True
    update_weight: float = field(default=0.1, metadata=bounds(1e-6, 1.0))
    gate_px: float = field(default=7.0, metadata=bounds(0.1, 1000.0))
    min_corners: int = field(default=3, metadata=bounds(1, 64))
    start_contiguity: int = field(default=20, metadata=bounds(0, 100_000))
    recheck_period_us: int = field(default=300_000, metadata=bounds(1_000, 100_000_000))
    recheck_threshold_px: float = field(default=15.0, metadata=bounds(0.1, 1000.0))
    recheck_peak_fraction: float = field(default=0.5, metadata=bounds(0.0, 1.0))
    recheck_speed_gain_s: float = field(default=0.1, metadata=bounds(0.0, 10.0))
    min_check_corner_events: int = field(default=20, metadata=bounds(0, 1_000_000))
    min_corner_updates: int = field(default=3, metadata=bounds(0, 1_000_000))
    max_failed_checks: int = field(default=3, metadata=bounds(1, 1000))
    velocity_aware: bool = False
    silent_across_cos: float = field(default=0.35, metadata=bounds(0.0, 1.0))
    silent_behind_cos: float = field(default=-0.85, metadata=bounds(-1.0, 0.0))


@dataclass(frozen=True)
class OutlineConfig(Config):
    """Corners recovered from the outline of the newest events (`ebvs_gym.perception.outline`,
    ours, beyond the paper: the velocity-aware half that brings back the corners a motion
    silences; off by default, the paper's behaviour).

    Attributes:
        enabled: report the outline's corners instead of the detector's wherever the outline
            has three or more (needs a motion hint); the detector's locate the object.
        window_px: the outline is the pixels that fired within this much image motion of the
            pipeline time (ours: 2.5 px, a band a few pixels wide along every edge that moves
            across itself), each moved along the hint to the pipeline time.
        max_window_us: the window never reaches further back than this (a slow camera).
        min_speed_px_per_s: below this image speed at the corners nothing is completed: a still
            camera's newest events are noise, not an outline.
        min_component_px: only groups of at least this many touching pixels count: an edge
            fires a band of them, the noise the filter lets through specks (ours).
        margin_px: only pixels within the corners' largest distance from their mean plus this
            count, so that other objects far from this one do not join its outline.
        turn_deg: an outline point is a corner when the outline turns by more than this between
            the points ``arc_px`` before and after it along the hull.
        arc_px: that arc's length.
        nms_px: corners closer than this to a sharper one are dropped.
        border_px: corners closer than this to the sensor's edge are dropped: where the view
            cuts the object, its outline turns too.
    """

    enabled: bool = False
    window_px: float = field(default=2.5, metadata=bounds(0.1, 100.0))
    max_window_us: int = field(default=50_000, metadata=bounds(100, 10_000_000))
    min_speed_px_per_s: float = field(default=5.0, metadata=bounds(0.0, 1e6))
    min_component_px: int = field(default=12, metadata=bounds(1, 10_000))
    margin_px: float = field(default=30.0, metadata=bounds(0.0, 1000.0))
    turn_deg: float = field(default=35.0, metadata=bounds(1.0, 179.0))
    arc_px: float = field(default=5.0, metadata=bounds(0.5, 100.0))
    nms_px: float = field(default=5.0, metadata=bounds(0.0, 100.0))
    border_px: float = field(default=2.0, metadata=bounds(0.0, 100.0))


@dataclass(frozen=True)
class GroupingConfig(Config):
    """Corners grouped into objects and one chosen (`ebvs_gym.perception.grouping`; ours,
    beyond the paper, which sees one object: off by default, the paper's behaviour).

    Attributes:
        enabled: group the heat-map's peaks and keep the chosen object's only.
        edge_window_px: the edges are the pixels that fired within this much image motion at
            the peaks (with a motion hint) before the latest corner event: while the camera
            moves that event is now, a still camera keeps the outline it saw last (ours: the
            outline's band, `OutlineConfig.window_px`, a little wider).
        edge_window_us: the window without a hint (ours: 3 px at 60 px/s).
        max_edge_window_us: the window never reaches further back than this (a slow camera).
        peak_threshold_share: with grouping, the heat-map's peaks are read at this share of
            ``heatmap.peak_threshold``, and each group keeps those of its corners that reach
            ``relative_peak`` of its strongest: the map's cap is its strongest corner's, so
            with several objects in view a weaker object's corners stay below the paper's 0.7
            (ours: 0.21 at the paper's threshold; a preset that raises the heat-map's
            threshold, as ``textured`` does, raises this one with it).
        relative_peak: that share (the paper's threshold 0.7 is a quarter of the
            implementation's cap 2.8: one object's steady map keeps what it keeps alone).
        link_radius_px: edge pixels this near each other join one outline (the dilation that
            closes the gaps a sparse edge leaves; ours).
        cluster_radius_px: corners of one outline farther than this from every other corner
            of it form objects apart (single linkage; corners on no outline group by this
            distance alone; ours: above the longest side of a prism at the working height).
        coverage_radius_px: a point of the corners' hull is covered when an edge pixel lies
            this near it (ours: the heat-map's peaks lag their corner by about 2 px).
        min_coverage: a group is closed when at least this share of its hull's perimeter is
            covered (ours: an edge along the image motion fires few events, a third of a
            triangle's perimeter).
        interior_scale: the inside of a group's hull is the hull shrunk by this about its
            corners' mean, clear of the band its sides fire (ours).
        max_interior: a closed group's inside has at most this share of edge pixels: a prism's
            top face is plain, a texture's marks lie inside the hull of their corners (ours).
        min_explained: a closed group's hull sides (within ``coverage_radius_px``) hold at
            least this share of the edge pixels within its size (plus a margin) of its centre:
            a prism's outline lies along its sides, a can's arcs bulge out of the hull of its
            false corners (ours).
        reject_open: never choose a group that is not closed (texture corners); else an open
            group is chosen when no group is closed (ours: off, a moving object's outline
            opens where a side runs along the motion or leaves the view).
        size_tolerance: a named target's size range is widened by this share each way (ours).
        max_extra_corners: a group with more corners than a named target's by more than this
            is never chosen (ours: one false corner; two more is another object, a pentagon for
            a triangle; fewer are a part of the target in view, or its silent corners).
        strict_target: with a named target, no group rather than one that cannot be it: none
            whose size lies outside the widened range, no closed group of another corner
            count (ours: off; the clutter preset's, where the distractors are the other shapes).
        strict_min_explained: with ``strict_target``, no group whose hull's sides hold less
            than this share of the edges around it, open or closed (ours: a can's false
            corners hold about half of its arcs, a prism's seen in part or moving 0.9 and
            more; ``min_explained`` decides closed outlines).
        max_angle_error_deg: with ``strict_target``, no group of the named target's corner
            count (or an open one with a spare corner, none of whose subsets fits) whose
            interior angles differ from the shape's by more than this (ours: a kite's are
            30-60 deg from a rectangle's, a hexagon missing a corner's 12-48 deg from a
            pentagon's, a pentagon's four corners 24 deg and more from a triangle's).
        max_closed_angle_error_deg: a closer bound for a closed group, seen whole, never
            looser than ``max_angle_error_deg`` (ours: the pentagon's closed outlines 2-8 deg
            from its angles, 10.5 at most, over four dev episodes; a hexagon missing a
            corner, closed, 17-18.5 deg).
        max_spare_offset_share: with that test, an open group's spare corner lies no farther
            outside the polygon of the others than this share of its size (ours: a false
            corner lies on the outline, 0-0.03 of it; a hexagon's fifth corner in view lies
            0.46-0.49 outside the rectangle of four of them, which a rectangle's angles fit).
        min_contrast_votes: with ``strict_target`` and a named target's contrast, a group's
            contrast is judged from this many of its sides' points moving across them at
            least (`grouping.outline_contrast`; fewer: not judged. Ours: a group seen whole
            and moving gives 20-45, one seen in part often under 20; 20 let a white sheet
            through, 93 % against 95 % at 10).
        max_contrast_disagreement: with ``strict_target``, no group whose contrast is the
            other way from the target's by more than this (ours: a white sheet of the
            cuboid's size measures +0.8 to +1, the dark prisms -0.1 to -1).
        vertex_share: a named target's corners nearer each other than this share of its least
            size count as one for its corner count (`grouping.vertex_count`; ours: away from
            the view's centre a prism shows its base's vertices beside its top's, 10-15 px
            apart at the view's corners, while a side of the paper's shapes is at least 1.2
            times the size).
        tracked_margin_px: a tracking re-check reads the peaks within this of the tracked
            corners' circle (`grouping.tracked_peaks`) as one object, kept if it passes as the
            target, instead of grouping them by their outline (ours: the corners' motion
            between re-checks and the peaks' lag, well inside the 4 cm the distractors keep
            from the object).
        confirm_margin_px: with ``strict_target``, an open group whose centre lies so far
            inside the view that the target's largest circle about it, widened by this,
            fits in it (the whole object would be in view, and its outline is not closed) is
            kept only on the object last chosen closed, moved with the image motion, while
            that stays in view; 0: off (ours, configs/env/clutter.yaml: a distractor's part
            in full view, a kite's or a pentagon's four corners of five, never closes, while
            the target's closes within 0.4 s of coming into full view on the dev seeds).
    """

    enabled: bool = False
    edge_window_px: float = field(default=3.0, metadata=bounds(0.1, 100.0))
    edge_window_us: int = field(default=50_000, metadata=bounds(100, 10_000_000))
    max_edge_window_us: int = field(default=300_000, metadata=bounds(100, 10_000_000))
    peak_threshold_share: float = field(default=0.3, metadata=bounds(1e-6, 1.0))
    relative_peak: float = field(default=0.25, metadata=bounds(0.0, 1.0))
    link_radius_px: int = field(default=2, metadata=bounds(0, 32))
    cluster_radius_px: float = field(default=90.0, metadata=bounds(1.0, 10_000.0))
    coverage_radius_px: int = field(default=3, metadata=bounds(0, 32))
    min_coverage: float = field(default=0.6, metadata=bounds(0.0, 1.0))
    interior_scale: float = field(default=0.6, metadata=bounds(0.05, 1.0))
    max_interior: float = field(default=0.1, metadata=bounds(0.0, 1.0))
    min_explained: float = field(default=0.8, metadata=bounds(0.0, 1.0))
    reject_open: bool = False
    size_tolerance: float = field(default=0.15, metadata=bounds(0.0, 10.0))
    max_extra_corners: int = field(default=1, metadata=bounds(0, 64))
    strict_target: bool = False
    strict_min_explained: float = field(default=0.5, metadata=bounds(0.0, 1.0))
    max_angle_error_deg: float = field(default=20.0, metadata=bounds(0.0, 180.0))
    max_closed_angle_error_deg: float = field(default=14.0, metadata=bounds(0.0, 180.0))
    max_spare_offset_share: float = field(default=0.25, metadata=bounds(0.0, 10.0))
    min_contrast_votes: int = field(default=10, metadata=bounds(1, 100_000))
    max_contrast_disagreement: float = field(default=0.5, metadata=bounds(0.0, 1.0))
    vertex_share: float = field(default=0.5, metadata=bounds(0.0, 2.0))
    tracked_margin_px: float = field(default=6.0, metadata=bounds(0.0, 100.0))
    confirm_margin_px: float = field(default=0.0, metadata=bounds(0.0, 1000.0))


@dataclass(frozen=True)
class SaveConfig(Config):
    """SAVE: virtual events of the centroid and the desired point; the contiguity count.

    Attributes:
        update_period_us: the centroid is re-evaluated (a virtual event, the contiguity count,
            the tracking check and the heat-map's motion shift) every this much event time
            (ours: 10 ms).
        contiguity_radius_px: an update is contiguous when p_voc moved at most this far since
            the previous one (ours), after the image motion of a hint is removed.
        contiguity_threshold: C_th: the centroid is valid from this count on (paper 3).
        trail_us: the SAVE image shows the centroid's virtual events of this long (ours).
    """

    update_period_us: int = field(default=10_000, metadata=bounds(100, 1_000_000))
    contiguity_radius_px: float = field(default=2.0, metadata=bounds(0.0, 1000.0))
    contiguity_threshold: int = field(default=3, metadata=bounds(0, 10_000))
    trail_us: int = field(default=300_000, metadata=bounds(0, 100_000_000))


@dataclass(frozen=True)
class PerceptionConfig(Config):
    """All perception settings, one section per stage of the data path."""

    filter: FilterConfig = field(default_factory=FilterConfig)
    sae: SaeConfig = field(default_factory=SaeConfig)
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    heatmap: HeatMapConfig = field(default_factory=HeatMapConfig)
    tracking: TrackingConfig = field(default_factory=TrackingConfig)
    outline: OutlineConfig = field(default_factory=OutlineConfig)
    save: SaveConfig = field(default_factory=SaveConfig)
    grouping: GroupingConfig = field(default_factory=GroupingConfig)
