"""Corners grouped into objects, and one chosen (ours, beyond the paper; an option).

The paper sees one prism on a plain table, so every heat-map peak is one of its corners and
their mean is its centroid. With other objects in view, or a textured table, the peaks are the
corners of several outlines and of none. :func:`group_corners` groups them by the events'
connected edges: the pixels that fired recently, dilated so that a sparse edge stays one
piece, fall into connected components, and the corners on one component, within single
linkage of each other, are one object (corners on no edge group by distance alone). A group is
*closed* when the edges cover most of its corners' hull and the hull's sides explain most of
the edges around it: a prism's sides fire along their whole length around a plain top face,
while a texture's corners span a hull that no edge follows, or one with marks inside it, and a
can's false corners one that its round outline bulges out of. :func:`select_group`
then picks a closed group before an open one, the named target by its corner count, size and
(strict) interior angles, else the group nearest the view's centre. A tracked object is held
by its corners instead (:func:`tracked_peaks`): its re-check keeps their group, not a fresh
choice.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, replace

import cv2
import numpy as np

from ebvs_gym.perception.config import GroupingConfig
from ebvs_gym.perception.motion import ImageMotion

_SHIFT = 4  # fractional bits of the polygon's vertices given to cv2.polylines

__all__ = [
    "CornerGroup",
    "TargetPrior",
    "angle_error_deg",
    "edge_image",
    "edge_polarity",
    "group_corners",
    "interior_angles_deg",
    "judge_contrast",
    "open_group_allowed",
    "outline_contrast",
    "point_in_view",
    "select_group",
    "tracked_peaks",
    "vertex_count",
]


@dataclass(frozen=True)
class CornerGroup:
    """One object's corners.

    Attributes:
        corners: (k, 2) float64 (x, y) px: the corners of their convex hull by increasing
            angle about their mean in image coordinates (clockwise as seen, from the left),
            then those inside it.
        centre: (2,) px, their mean (the paper's centroid of this object).
        size_px: the largest centre-to-corner distance.
        closed: its outline is closed: edges cover the hull's perimeter.
        index: (k,) the rows of these corners in the array grouped.
        explained: the share of the edges around it that its hull's sides hold (a polygon's
            outline lies along them, a can's arcs bulge out); 1 with fewer than three corners.
        contrast: brighter (up to +1) or darker (down to -1) than what lies about it, from
            its outline's polarity (`outline_contrast`); 0: not known.
    """

    corners: np.ndarray
    centre: np.ndarray
    size_px: float
    closed: bool
    index: np.ndarray
    explained: float = 1.0
    contrast: float = 0.0


@dataclass(frozen=True)
class TargetPrior:
    """What the robot knows of the object to pick: its corner count and its size in the image.

    Attributes:
        n_corners: the polygon's vertices.
        size_px_range: (low, high) circumradius in pixels.
        angles_deg: its interior angles, any order; empty: not known. A camera looking
            straight down sees a top face parallel to the sensor, its angles unchanged.
        contrast: +1 brighter than the table, -1 darker, 0 not known.

    Raises:
        ValueError: on fewer than one corner, a range that is not 0 < low <= high, angles
            that are not one per corner, or a contrast that is not -1, 0 or +1.
    """

    n_corners: int
    size_px_range: tuple[float, float]
    angles_deg: tuple[float, ...] = ()
    contrast: int = 0

    def __post_init__(self) -> None:
        if int(self.n_corners) != self.n_corners or self.n_corners < 1:
            raise ValueError(
                f"TargetPrior.n_corners must be a positive integer, got {self.n_corners!r}"
            )
        low, high = self.size_px_range
        if not (np.isfinite(low) and np.isfinite(high) and 0 < low <= high):
            raise ValueError(
                f"TargetPrior.size_px_range must be 0 < low <= high, got {self.size_px_range!r}"
            )
        if self.angles_deg and len(self.angles_deg) != self.n_corners:
            raise ValueError(
                f"TargetPrior.angles_deg must be one per corner ({self.n_corners}), got "
                f"{len(self.angles_deg)}"
            )
        if self.contrast not in (-1, 0, 1):
            raise ValueError(f"TargetPrior.contrast must be -1, 0 or +1, got {self.contrast!r}")


def edge_image(latest_us: np.ndarray, t_us: int, window_us: float) -> np.ndarray:
    """(H, W) uint8, 1 where the SAE's latest event is at or after ``t_us - window_us``."""
    return (latest_us >= t_us - window_us).view(np.uint8)


def _disk(radius: int) -> np.ndarray:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))


def group_corners(
    corners: np.ndarray,
    edges: np.ndarray,
    config: GroupingConfig,
    strengths: np.ndarray | None = None,
    together: np.ndarray | None = None,
) -> list[CornerGroup]:
    """The corners grouped into objects, largest group first.

    Args:
        corners: (K, 2) corners (x, y) px, e.g. the heat-map's peaks.
        edges: (H, W) uint8 or bool, nonzero where events fell recently (`edge_image`).
        config: the grouping settings.
        strengths: (K,) the corners' heat-map values: each group keeps those of its corners
            that reach ``config.relative_peak`` of its strongest. None: every corner counts.
        together: (K,) bool, corners of one object whatever the edges link (a tracked
            object's, `tracked_peaks`), with every corner the edges link to them. None: none.

    Returns:
        The groups; every corner kept in exactly one.

    Raises:
        ValueError: on corners that are not (K, 2) finite numbers, edges that are not 2-D, or
            strengths or ``together`` that are not one per corner.
    """
    corners = np.asarray(corners, dtype=np.float64)
    if corners.ndim != 2 or corners.shape[1] != 2 or not np.all(np.isfinite(corners)):
        raise ValueError(f"corners must be (K, 2) finite (x, y) px, got shape {corners.shape}")
    edges = np.asarray(edges)
    if edges.ndim != 2:
        raise ValueError(f"edges must be an (H, W) image, got shape {edges.shape}")
    if strengths is not None:
        strengths = np.asarray(strengths, dtype=np.float64)
        if strengths.shape != (len(corners),):
            raise ValueError(
                f"strengths must be one per corner ({len(corners)},), got {strengths.shape}"
            )
    if together is not None:
        together = np.asarray(together)
        if together.shape != (len(corners),) or together.dtype != bool:
            raise ValueError(
                f"together must be one bool per corner ({len(corners)},), got "
                f"{together.dtype} {together.shape}"
            )
    if len(corners) == 0:
        return []
    mask = (edges != 0).view(np.uint8)
    linked = cv2.dilate(mask, _disk(config.link_radius_px)) if config.link_radius_px else mask
    _, labels = cv2.connectedComponents(linked, connectivity=8)
    height, width = mask.shape
    xs = np.clip(np.rint(corners[:, 0]).astype(np.int64), 0, width - 1)
    ys = np.clip(np.rint(corners[:, 1]).astype(np.int64), 0, height - 1)
    # The heat-map's peak may lag its corner by a pixel or two: the outline near it counts.
    near = cv2.dilate(labels.astype(np.float32), _disk(config.coverage_radius_px))
    outline = np.where(labels[ys, xs] > 0, labels[ys, xs], near[ys, xs].astype(np.int64))
    # Single linkage: one outline's corners within the radius of each other (corners on no
    # outline, label 0, by distance alone).
    distance = np.hypot(*(corners[:, None] - corners[None]).transpose(2, 0, 1))
    linked_pairs = (distance <= config.cluster_radius_px) & (outline[:, None] == outline[None])
    if together is not None:
        linked_pairs |= together[:, None] & together[None]
    n_groups, member = _components(linked_pairs)
    covered = (
        cv2.dilate(mask, _disk(config.coverage_radius_px)) if config.coverage_radius_px else mask
    )
    groups = []
    for g in range(n_groups):
        index = np.flatnonzero(member == g)
        if strengths is not None:
            index = index[strengths[index] >= config.relative_peak * strengths[index].max()]
        groups.append(_group(corners, index, mask, covered, config))
    return sorted(groups, key=lambda grp: -len(grp.index))


def _components(adjacent: np.ndarray) -> tuple[int, np.ndarray]:
    """Connected components of a symmetric boolean adjacency matrix: (count, label of each)."""
    labels = np.arange(len(adjacent))
    while True:  # each node takes its neighbours' least label until none changes
        spread = np.where(adjacent, labels[None, :], len(labels)).min(axis=1)
        if np.array_equal(spread, labels):
            break
        labels = spread
    _, labels = np.unique(labels, return_inverse=True)
    return int(labels.max()) + 1, labels


def _group(
    corners: np.ndarray,
    index: np.ndarray,
    mask: np.ndarray,
    covered: np.ndarray,
    config: GroupingConfig,
) -> CornerGroup:
    """The group of ``corners[index]``, its hull's corners first, by their angle about the
    mean; closed when ``covered`` (the dilated edges) covers enough of the hull's perimeter,
    ``mask`` (the edges) little of its inside, and the hull's sides explain enough of the
    edges around it."""
    points = corners[index]
    centre = points.mean(axis=0)
    size = float(np.hypot(*(points - centre).T).max()) if len(points) else 0.0
    closed, explained = False, 1.0
    if len(points) >= 3:
        hull = cv2.convexHull(points.astype(np.float32), returnPoints=False).ravel()
        hull = hull[np.argsort(np.arctan2(*(points[hull] - centre).T[::-1]))]
        order = np.concatenate([hull, np.setdiff1d(np.arange(len(points)), hull)])
        points, index = points[order], index[order]
        polygon = points[: len(hull)]
        explained = _explained(polygon, centre, size, mask, config.coverage_radius_px)
        closed = (
            explained >= config.min_explained
            and _coverage(polygon, covered) >= config.min_coverage
            and _inside(polygon, centre, mask, config.interior_scale) <= config.max_interior
        )
    return CornerGroup(points, centre, size, bool(closed), index, explained)


def _inside(polygon: np.ndarray, centre: np.ndarray, mask: np.ndarray, scale: float) -> float:
    """Share of the pixels of ``polygon`` shrunk by ``scale`` about ``centre`` that are set in
    ``mask`` (0 when it covers no pixel)."""
    inner = np.rint((polygon - centre) * scale + centre).astype(np.int32)
    x0, y0 = np.maximum(inner.min(axis=0), 0)
    x1, y1 = np.minimum(inner.max(axis=0) + 1, mask.shape[::-1])
    if x1 <= x0 or y1 <= y0:
        return 0.0
    area = np.zeros((y1 - y0, x1 - x0), dtype=np.uint8)
    cv2.fillPoly(area, [inner - (x0, y0)], 1)
    n = int(area.sum())
    return float((mask[y0:y1, x0:x1] & area).sum()) / n if n else 0.0


def _explained(
    polygon: np.ndarray, centre: np.ndarray, size: float, mask: np.ndarray, radius: int
) -> float:
    """Share of the edge pixels of ``mask`` within ``size`` + ``radius`` + 2 of ``centre`` that
    lie within ``radius`` + 1 of the closed ``polygon``'s sides (OpenCV's line of thickness
    2 ``radius`` + 1; 1 when there are none): a polygon's outline lies along its sides, a
    circle's arcs and a texture's marks do not."""
    reach = size + radius + 2.0
    height, width = mask.shape
    x0, y0 = (max(int(np.floor(c - reach)), 0) for c in centre)
    x1, y1 = (
        min(int(np.ceil(centre[0] + reach)) + 1, width),
        min(int(np.ceil(centre[1] + reach)) + 1, height),
    )
    if x1 <= x0 or y1 <= y0:
        return 1.0
    ys, xs = np.mgrid[y0:y1, x0:x1]
    around = (np.hypot(xs - centre[0], ys - centre[1]) <= reach) & (mask[y0:y1, x0:x1] != 0)
    n = int(around.sum())
    if n == 0:
        return 1.0
    sides = np.zeros((y1 - y0, x1 - x0), dtype=np.uint8)
    corners = np.rint((polygon - (x0, y0)) * (1 << _SHIFT)).astype(np.int32)
    cv2.polylines(sides, [corners], True, 1, thickness=2 * radius + 1, shift=_SHIFT)
    return float((around & (sides != 0)).sum()) / n


def _coverage(polygon: np.ndarray, covered: np.ndarray) -> float:
    """Share of the closed polygon's perimeter, sampled every pixel, on nonzero ``covered``."""
    ends = np.roll(polygon, -1, axis=0)
    lengths = np.hypot(*(ends - polygon).T)
    perimeter = float(lengths.sum())
    if perimeter <= 0:
        return 0.0
    samples = []
    for a, b, length in zip(polygon, ends, lengths, strict=True):
        s = (np.arange(max(int(np.ceil(length)), 1)) + 0.5) / max(np.ceil(length), 1.0)
        samples.append(a + s[:, None] * (b - a))
    points = np.rint(np.concatenate(samples)).astype(np.int64)
    height, width = covered.shape
    inside = (
        (points[:, 0] >= 0) & (points[:, 0] < width) & (points[:, 1] >= 0) & (points[:, 1] < height)
    )
    hits = covered[points[inside, 1], points[inside, 0]] != 0
    return float(hits.sum()) / len(points)


def select_group(
    groups: Sequence[CornerGroup],
    centre_px: tuple[float, float],
    target: TargetPrior | None = None,
    *,
    reject_open: bool = False,
    size_tolerance: float = 0.0,
    max_extra_corners: int | None = None,
    strict_target: bool = False,
    vertex_radius_px: float = 0.0,
    min_explained: float = 0.0,
    max_angle_error_deg: float = 180.0,
    max_closed_angle_error_deg: float = 180.0,
    max_spare_offset: float = np.inf,
    max_contrast_disagreement: float = 1.0,
) -> CornerGroup | None:
    """The object to servo on: the named target, else the group nearest ``centre_px``; closed
    groups before open ones.

    With a target, the groups are ranked by their size lying outside the target's range
    (widened by ``size_tolerance`` of it each way), then by being open, then by how far their
    corner count is from the target's and their size from the range, then by their distance
    from ``centre_px``; without one, by being open, then by that distance.

    Args:
        groups: the candidates (`group_corners`).
        centre_px: the view's centre (x, y) px.
        target: the named shape's prior, or None.
        reject_open: never choose a group that is not closed.
        size_tolerance: share by which the target's size range is widened each way.
        max_extra_corners: with a target, never choose a group with more corners than the
            target's by more than this (None: any count); fewer are a part of it in view.
        strict_target: with a target, never choose a group whose size lies outside its
            widened range, nor a closed group of another corner count (a whole object of
            another shape): no group rather than a wrong one, and the search goes on.
        vertex_radius_px: with a target, corners nearer each other than this (single
            linkage) count as one corner (`vertex_count`).
        min_explained: with ``strict_target``, never choose a group, open or closed, whose
            hull's sides explain less than this share of the edges around it (a can).
        max_angle_error_deg: with ``strict_target`` and the target's angles, never choose a
            group of as many corners (or an open one with extra corners, each a vertex, none of
            whose subsets of as many fits), all on its hull, whose interior angles differ from
            the target's by more than this (`angle_error_deg`: a kite for a rectangle, a
            pentagon's four corners for a triangle).
        max_closed_angle_error_deg: a closer bound for a closed group, seen whole, whose
            corners are measured best (a hexagon missing a corner: 18 deg from a pentagon's);
            never looser than ``max_angle_error_deg``.
        max_spare_offset: with that angle test, a spare corner lies no farther outside the
            subset's polygon than this share of its size (`angle_error_deg`).
        max_contrast_disagreement: with ``strict_target`` and the target's contrast, never
            choose a group whose contrast is the other way by more than this (a white sheet
            for a dark cuboid of its size).

    Returns:
        The chosen group, or None when no candidate is left.
    """
    centre = np.asarray(centre_px, dtype=np.float64)
    if target is not None:
        low, high = target.size_px_range
        low, high = low * (1 - size_tolerance), high * (1 + size_tolerance)

    def outside(group: CornerGroup) -> float:
        return max(low - group.size_px, group.size_px - high, 0.0)

    # Each group's vertices beyond the target's (corners nearer than the radius count once).
    extras = {
        id(g): vertex_count(g.corners, vertex_radius_px) - target.n_corners
        for g in (groups if target is not None else ())
    }

    closed_bound = min(max_closed_angle_error_deg, max_angle_error_deg)

    def allowed(group: CornerGroup) -> bool:
        if reject_open and not group.closed:
            return False
        if target is None:
            return True
        extra = extras[id(group)]
        if max_extra_corners is not None and extra > max_extra_corners:
            return False
        if not strict_target:
            return True
        if (
            (extra != 0 and group.closed)
            or outside(group) > 0.0
            or group.explained < min_explained
            or group.contrast * target.contrast < -max_contrast_disagreement
        ):
            return False
        # The angles last, the one test that searches (a subset per spare corner).
        distinct = len(group.corners) - target.n_corners == extra  # no vertex counted once
        spare = max(extra, 0) if distinct else 0
        error = angle_error_deg(group.corners, target.angles_deg, spare, max_spare_offset)
        return error <= (closed_bound if group.closed else max_angle_error_deg)

    candidates = [g for g in groups if allowed(g)]
    if not candidates:
        return None

    def rank(group: CornerGroup) -> tuple[float, ...]:
        distance = float(np.hypot(*(group.centre - centre)))
        if target is None:
            return (not group.closed, distance)
        miscount = abs(extras[id(group)])
        return (outside(group) > 0.0, not group.closed, miscount, outside(group), distance)

    return min(candidates, key=rank)


def interior_angles_deg(polygon: np.ndarray) -> np.ndarray:
    """The interior angles (deg) of a convex polygon's vertices (n, 2), in their order."""
    polygon = np.asarray(polygon, dtype=np.float64)
    before, after = np.roll(polygon, 1, axis=0) - polygon, np.roll(polygon, -1, axis=0) - polygon
    cos = (before * after).sum(axis=1) / (
        np.hypot(*before.T) * np.hypot(*after.T) + np.finfo(float).tiny
    )
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def angle_error_deg(
    corners: np.ndarray,
    angles_deg: Sequence[float],
    extra: int = 0,
    max_spare_offset: float = np.inf,
) -> float:
    """How far the corners' polygon is from a shape of those interior angles: the largest
    difference of their angles, both sorted (deg). With up to ``extra`` corners more than
    angles, the least such error over the subsets that leave those out (a false corner beside
    the shape's) and lie no farther outside the subset's polygon than ``max_spare_offset`` of
    its size (its largest distance from its corners' mean): a false corner lies by the shape's
    outline, another polygon's vertex beyond it (a hexagon's fifth corner outside the
    rectangle of four of them); 180 when no subset leaves its spares that near. 0 when it
    cannot tell: no angles, fewer corners (a part in view), more than ``extra`` more, or a
    corner inside the others' hull."""
    corners = np.asarray(corners, dtype=np.float64).reshape(-1, 2)
    n = len(angles_deg)
    if n < 3 or not n <= len(corners) <= n + extra:
        return 0.0
    wanted = np.sort(np.asarray(angles_deg, dtype=np.float64))
    errors, too_far = [], False
    for subset in itertools.combinations(range(len(corners)), n):
        points = corners[list(subset)].astype(np.float32)
        hull = cv2.convexHull(points)
        if len(hull) != n:
            continue
        spares = np.delete(corners, subset, axis=0)
        if len(spares) and np.isfinite(max_spare_offset):
            size = np.hypot(*(points - points.mean(axis=0)).T).max()
            outside = [-cv2.pointPolygonTest(hull, (float(x), float(y)), True) for x, y in spares]
            if max(outside) > max_spare_offset * size:
                too_far = True
                continue
        polygon = hull.reshape(-1, 2).astype(np.float64)
        errors.append(np.abs(np.sort(interior_angles_deg(polygon)) - wanted).max())
    if errors:
        return float(min(errors))
    return 180.0 if too_far else 0.0


def outline_contrast(
    corners: np.ndarray,
    polarity: np.ndarray,
    motion: ImageMotion,
    reach_px: int = 3,
    min_speed_px_per_s: float = 5.0,
) -> tuple[float, int]:
    """Whether the object the corners outline is brighter or darker than what lies about it,
    from its sides' latest events against the image motion: a side moving outward (along its
    outward normal) covers the background, so it fires ON where the object is the brighter
    and OFF where it is the darker; a side moving inward the other way round.

    Args:
        corners: (k, 2) px; their convex hull is the outline (fewer than 3 vertices: none).
        polarity: (H, W) +1 where a pixel's latest recent event was ON, -1 OFF, 0 none.
        motion: the image motion (px/s).
        reach_px: the events within this of a side, across it, are the side's.
        min_speed_px_per_s: a side's point moving across it slower than this does not vote.

    Returns:
        (contrast, votes): the mean of the voting side points' votes in [-1, 1] (+1: brighter
        than about it, -1 darker; 0 without votes) and their number.
    """
    corners = np.asarray(corners, dtype=np.float64).reshape(-1, 2)
    hull = cv2.convexHull(corners.astype(np.float32)).reshape(-1, 2).astype(np.float64)
    if len(hull) < 3:
        return 0.0, 0
    points, normals = [], []
    for a, b in zip(hull, np.roll(hull, -1, axis=0), strict=True):
        side = b - a
        length = float(np.hypot(*side))
        if length < 1.0:
            continue
        # OpenCV's hull runs clockwise as the image shows it (y down), so this points out.
        normal = np.array([side[1], -side[0]]) / length
        # Away from the corners, where two sides' events meet.
        t = np.linspace(0.2, 0.8, max(int(0.6 * length), 1))
        points.append(a + t[:, None] * side)
        normals.append(np.broadcast_to(normal, (len(t), 2)))
    if not points:
        return 0.0, 0
    points, normals = np.vstack(points), np.vstack(normals)
    across = np.einsum("ij,ij->i", motion.velocity(points), normals)
    offsets = np.arange(-reach_px, reach_px + 1)
    samples = np.rint(points[:, None, :] + offsets[None, :, None] * normals[:, None, :])
    height, width = polarity.shape
    x = np.clip(samples[..., 0].astype(np.int64), 0, width - 1)
    y = np.clip(samples[..., 1].astype(np.int64), 0, height - 1)
    fired = np.sign(polarity[y, x].sum(axis=1))
    voting = (np.abs(across) >= min_speed_px_per_s) & (fired != 0)
    votes = int(voting.sum())
    if votes == 0:
        return 0.0, 0
    return float((fired[voting] * np.sign(across[voting])).mean()), votes


def edge_polarity(
    latest_on_us: np.ndarray, latest_off_us: np.ndarray, edges: np.ndarray
) -> np.ndarray:
    """(H, W) int8, the polarity `outline_contrast` reads: on the ``edges`` (nonzero) +1 where a
    pixel's latest event was ON (the SAE's per-polarity times; a tie counts ON), -1 where it
    was OFF; 0 elsewhere."""
    on = latest_on_us >= latest_off_us
    return np.where(edges != 0, np.where(on, 1, -1), 0).astype(np.int8)


def judge_contrast(
    groups: Sequence[CornerGroup], polarity: np.ndarray, motion: ImageMotion, min_votes: int
) -> list[CornerGroup]:
    """The ``groups`` with their outline's contrast (`outline_contrast`) where at least
    ``min_votes`` of its points vote; the others as they are (contrast not known)."""
    judged = []
    for group in groups:
        contrast, votes = outline_contrast(group.corners, polarity, motion)
        judged.append(replace(group, contrast=contrast) if votes >= min_votes else group)
    return judged


def vertex_count(corners: np.ndarray, radius_px: float) -> int:
    """How many vertices ``corners`` show: those nearer each other than ``radius_px`` (single
    linkage) count once. A prism away from the view's centre shows its top's vertices and,
    beside them, its base's (the parallax of its height): twice the corners of its shape."""
    corners = np.asarray(corners, dtype=np.float64).reshape(-1, 2)
    if radius_px <= 0.0 or len(corners) < 2:
        return len(corners)
    distance = np.hypot(*(corners[:, None] - corners[None]).transpose(2, 0, 1))
    return _components(distance < radius_px)[0]


def point_in_view(point: np.ndarray, view_size: tuple[int, int], inset: float = 0.0) -> bool:
    """Whether ``point`` (x, y) px lies at least ``inset`` px inside a view of ``view_size``
    (width, height)."""
    (x, y), (width, height) = point, view_size
    return bool(inset <= x <= width - 1 - inset and inset <= y <= height - 1 - inset)


def open_group_allowed(
    group: CornerGroup,
    view_size: tuple[int, int],
    reach_px: float,
    confirmed: tuple[np.ndarray, float] | None = None,
    near_px: float = 0.0,
) -> bool:
    """Whether an open ``group`` may be a named target no larger than ``reach_px``.

    An object in full view closes its outline (its sides fire as the camera moves); one the
    view's border cuts does not. So an open group may be the target where the circle of
    ``reach_px`` about its centre does not fit in the view (the border may cut it), or where
    its centre lies within ``near_px`` of the ``confirmed`` circle (centre (2,) px, radius
    px): the object last chosen closed, seen now in part (its outline broken by the motion).

    Args:
        group: the candidate.
        view_size: (width, height) px.
        reach_px: the target's largest circumradius, with any margin.
        confirmed: the object last chosen closed, or None.
        near_px: how far beyond the confirmed circle the centre may lie.
    """
    if not point_in_view(group.centre, view_size, reach_px):
        return True
    if confirmed is None:
        return False
    centre, radius = confirmed
    return bool(np.hypot(*(group.centre - centre)) <= radius + near_px)


def tracked_peaks(peaks: np.ndarray, tracked: np.ndarray, margin_px: float) -> np.ndarray:
    """Which of the ``peaks`` may be the tracked object's: those within ``margin_px`` of the
    circle about the ``tracked`` corners' mean through the farthest of them.

    A tracked object is named by its corners, not by its outline: turning about the cups'
    axis, each side's middle moves along the side and fires nothing, so the outline the
    grouping links corners by breaks into one piece per corner.

    Returns:
        (M,) bool, one per peak; all False without tracked corners.
    """
    peaks = np.asarray(peaks, dtype=np.float64).reshape(-1, 2)
    tracked = np.asarray(tracked, dtype=np.float64).reshape(-1, 2)
    if len(tracked) == 0:
        return np.zeros(len(peaks), bool)
    centre = tracked.mean(axis=0)
    radius = float(np.hypot(*(tracked - centre).T).max()) + margin_px
    return np.hypot(*(peaks - centre).T) <= radius
