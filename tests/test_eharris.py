"""eHarris alone: its filter tables, its corners at all four borders and corners of the frame, per
polarity, with threshold and k set apart; expected scores and positions from numpy directly."""

import numpy as np
import pytest

from ebvs_gym.events import EVENT_DTYPE
from ebvs_gym.perception import EHarrisConfig
from ebvs_gym.perception.eharris import (
    EHarrisDetector,
    _gaussian_window,
    _row_tables,
    binary_patch_score,
)

W, H = 40, 30  # not square: a swapped width and height shows
SMOOTH = np.array([1, 4, 6, 4, 1.0])
DERIV = np.array([-1, -2, 0, 2, 1.0])


def events(rows):
    """EVENT_DTYPE array from (x, y, p) rows, one microsecond apart."""
    out = np.zeros(len(rows), dtype=EVENT_DTYPE)
    for i, (x, y, p) in enumerate(rows):
        out[i] = (i + 1, x, y, p)
    return out


def gradients(patch):
    """I_x, I_y (5 x 5) of a 9 x 9 patch: the normalised 5 x 5 Sobel, correlated where it fits."""
    gx = np.outer(SMOOTH, DERIV) / 12.0
    p = patch.astype(float)
    ix = np.array([[(p[i : i + 5, j : j + 5] * gx).sum() for j in range(5)] for i in range(5)])
    iy = np.array([[(p[i : i + 5, j : j + 5] * gx.T).sum() for j in range(5)] for i in range(5)])
    return ix, iy


def score(patch, k=0.04):
    """det - k tr^2 of the Harris matrix with the sigma-1 Gaussian window summing to one."""
    ix, iy = gradients(patch)
    r2 = (np.arange(5)[:, None] - 2.0) ** 2 + (np.arange(5)[None, :] - 2.0) ** 2
    w = np.exp(-r2 / 2) / np.exp(-r2 / 2).sum()
    a, b, c = (w * ix * ix).sum(), (w * ix * iy).sum(), (w * iy * iy).sum()
    return a * c - b * b - k * (a + c) ** 2


def meeting_point(patch):
    """Least-squares point (dx, dy) of the 25 gradient lines, relative to the patch centre."""
    ix, iy = gradients(patch)
    m, rhs = np.zeros((2, 2)), np.zeros(2)
    for i in range(5):
        for j in range(5):
            g = np.array([ix[i, j], iy[i, j]])
            m += np.outer(g, g)
            rhs += np.outer(g, g) @ [j - 2, i - 2]
    return np.clip(np.linalg.solve(m, rhs), -4, 4)


def test_row_tables_are_the_5_tap_filters_of_every_9_bit_row():
    """Bit c of a row is column c; output j is the filter over columns j..j+4."""
    deriv, smooth = _row_tables()
    assert deriv.shape == smooth.shape == (512, 5)
    for row in range(512):
        bits = np.array([(row >> c) & 1 for c in range(9)], float)
        np.testing.assert_array_equal(deriv[row], np.correlate(bits, DERIV, "valid"))
        np.testing.assert_array_equal(smooth[row], np.correlate(bits, SMOOTH, "valid"))


def test_the_harris_window_is_the_sigma_1_gaussian_summing_to_one():
    r2 = (np.arange(5)[:, None] - 2.0) ** 2 + (np.arange(5)[None, :] - 2.0) ** 2
    expected = np.exp(-r2 / 2) / np.exp(-r2 / 2).sum()
    np.testing.assert_allclose(_gaussian_window(), expected, rtol=1e-12)


# The newest pixels of a filled quadrant whose vertex pixel is the event: 5 x 5 of the patch.
QUADRANT = [(dx, dy) for dy in range(5) for dx in range(5)]


def quadrant_patch(flip_x=False, flip_y=False):
    patch = np.zeros((9, 9), bool)
    patch[4:, 4:] = True
    return patch[:: -1 if flip_y else 1, :: -1 if flip_x else 1]


def place(origin, flip_x=False, flip_y=False, p=1):
    """Events of the quadrant about ``origin``, opening left when flip_x and up when flip_y, the
    vertex pixel last."""
    sx, sy = -1 if flip_x else 1, -1 if flip_y else 1
    rows = [(origin[0] + sx * dx, origin[1] + sy * dy, p) for dx, dy in QUADRANT[::-1]]
    return events(rows)


# Vertices on the outermost rows and columns that are scored (4 px in) and one further out, at
# each border; the quadrant opens away from the border so it fits in the frame.
BORDER_CASES = [
    ((4, 15), False, False, True),  # left
    ((3, 15), False, False, False),
    ((W - 5, 15), True, False, True),  # right
    ((W - 4, 15), True, False, False),
    ((20, 4), False, False, True),  # top
    ((20, 3), False, False, False),
    ((20, H - 5), False, True, True),  # bottom
    ((20, H - 4), False, True, False),
    ((4, 4), False, False, True),  # the four corners of the frame
    ((3, 3), False, False, False),
    ((W - 5, 4), True, False, True),
    ((W - 4, 3), True, False, False),
    ((4, H - 5), False, True, True),
    ((3, H - 4), False, True, False),
    ((W - 5, H - 5), True, True, True),
    ((W - 4, H - 4), True, True, False),
]


@pytest.mark.parametrize(("origin", "flip_x", "flip_y", "scored"), BORDER_CASES)
def test_corners_are_found_up_to_four_pixels_from_every_border(origin, flip_x, flip_y, scored):
    """A filled quadrant (score 14.4, above HC_th = 5) is a corner at its vertex pixel, placed
    where its gradient lines meet (by numpy), wherever its 9 x 9 patch fits in the frame."""
    patch = quadrant_patch(flip_x, flip_y)
    assert score(patch) > 14.0
    det = EHarrisDetector(EHarrisConfig(queue_size=len(QUADRANT)), W, H)
    is_corner, positions = det.detect(place(origin, flip_x, flip_y))
    assert not is_corner[:-1].any()  # the earlier patches hold fewer than 25 pixels
    assert is_corner[-1] == scored
    if scored:
        (dx, dy) = meeting_point(patch)
        # On the diagonal by symmetry, toward the outer edges (at 0.5 px), pulled in by the arms.
        assert abs(dx) == pytest.approx(abs(dy), abs=1e-9) and 0.3 < abs(dx) < 0.6
        assert np.sign(dx) == (1 if flip_x else -1) and np.sign(dy) == (1 if flip_y else -1)
        np.testing.assert_allclose(positions, [[origin[0] + dx, origin[1] + dy]], atol=1e-9)
    else:
        assert positions.shape == (0, 2)


def test_without_localize_a_corner_is_placed_at_its_event_pixel():
    det = EHarrisDetector(EHarrisConfig(queue_size=len(QUADRANT), localize=False), W, H)
    is_corner, positions = det.detect(place((W - 5, H - 5), True, True))
    assert is_corner[-1]
    np.testing.assert_array_equal(positions, [[W - 5, H - 5]])


def test_each_polarity_has_its_own_surface():
    """OFF events make a corner of their own: newer ON events in the patch change nothing, and an
    ON event at the vertex sees an unfilled ON patch. The same events all ON are no corner."""
    quadrant = place((20, 15), p=0)
    band = events([(20 + dx, 15 + dy, 1) for dx in range(-4, 0) for dy in range(-4, 5)])
    stream = np.concatenate([quadrant[:-1], band, quadrant[-1:]])
    stream["t"] = np.arange(1, stream.size + 1)
    det = EHarrisDetector(EHarrisConfig(queue_size=len(QUADRANT)), W, H)
    assert det.detect(stream)[0][-1]
    assert not det.detect(events([(20, 15, 1)]))[0].any()  # ON patch: band + 1 pixel, scored
    # All ON: the newest 25 are the vertex and the band's last 24 pixels.
    newest = np.zeros((9, 9), bool)
    newest[4, 4] = True
    for x, y, _ in [(e["x"], e["y"], 1) for e in band[-24:]]:
        newest[y - 11, x - 16] = True
    assert score(newest) < 5.0
    stream["p"] = 1
    det.reset()
    assert not det.detect(stream)[0][-1]


def l_patch():
    """A two-pixel-thick L with its vertex pixel at the centre (arms right and down)."""
    patch = np.zeros((9, 9), bool)
    patch[4:6, 4:] = patch[4:, 4:6] = True
    return patch


def l_events(origin=(20, 15), p=1):
    ys, xs = np.nonzero(l_patch())
    order = np.argsort((ys == 4) & (xs == 4), kind="stable")  # the vertex pixel last
    xs, ys = xs[order] + origin[0] - 4, ys[order] + origin[1] - 4
    return events([(x, y, p) for x, y in zip(xs, ys, strict=True)])


@pytest.mark.parametrize("k", [0.0, 0.04, 0.1])
def test_the_threshold_and_k_are_applied_as_given(k):
    """The L is a corner exactly when its score with this k (by numpy) is above the threshold:
    thresholds just below and above it, and k apart from the default."""
    s = score(l_patch(), k)
    assert binary_patch_score(l_patch(), k)[0] == pytest.approx(s, rel=1e-12)
    ev = l_events()
    for threshold, expected in ((s - 1e-6, True), (s + 1e-6, False)):
        cfg = EHarrisConfig(queue_size=ev.size, threshold=max(threshold, 0.0), harris_k=k)
        is_corner, _ = EHarrisDetector(cfg, W, H).detect(ev)
        assert is_corner[-1] == expected, threshold


def test_the_k_of_the_score_changes_the_decision():
    """With the default threshold 5 the L is a corner at k = 0.04 and not at k = 0.25: k is read."""
    assert score(l_patch(), 0.04) > 5.0 > score(l_patch(), 0.25)
    ev = l_events()
    for k, expected in ((0.04, True), (0.25, False)):
        cfg = EHarrisConfig(queue_size=ev.size, harris_k=k)
        assert EHarrisDetector(cfg, W, H).detect(ev)[0][-1] == expected


def test_state_carries_over_between_calls_and_reset_forgets_it():
    """The patch split over calls is the patch seen in one; after reset it is unfilled again."""
    ev = l_events()
    det = EHarrisDetector(EHarrisConfig(queue_size=ev.size), W, H)
    assert not det.detect(ev[:5])[0].any()
    assert det.detect(ev[5:])[0][-1]
    det.reset()
    assert not det.detect(ev[-1:])[0].any()
    is_corner, positions = det.detect(ev[:0])
    assert is_corner.shape == (0,) and positions.shape == (0, 2)


def test_patch_scores_of_any_truthy_values_and_of_the_wrong_shape():
    ell = l_patch()
    assert binary_patch_score(ell * 7)[0] == pytest.approx(score(ell), rel=1e-12)
    np.testing.assert_allclose(binary_patch_score(ell)[1], meeting_point(ell), atol=1e-9)
    with pytest.raises(ValueError, match=r"patch must be 9 x 9, got \(9, 8\)"):
        binary_patch_score(np.zeros((9, 8)))


def test_the_meeting_point_is_clipped_to_the_patch_and_zero_for_parallel_lines():
    """A wedge whose edges meet 6 px off the centre (by numpy) is placed on the patch's edge, on
    each of its four sides; a straight edge (parallel lines) gives the centre."""
    yy, xx = np.mgrid[0:9, 0:9] - 4
    wedge = (yy > 0.3 * (xx - 8)) & (yy < -0.3 * (xx - 8))  # edges meet 8 px right
    assert abs(gradients(wedge)[1]).sum() > 1.0  # two slanted edges, not one
    for patch, side in (
        (wedge, (4, 0)),
        (wedge[:, ::-1], (-4, 0)),
        (wedge.T, (0, 4)),
        (wedge.T[::-1], (0, -4)),
    ):
        np.testing.assert_allclose(meeting_point(patch), side, atol=1e-12)  # numpy's, clipped
        np.testing.assert_allclose(binary_patch_score(patch)[1], side, atol=1e-12)
    edge = xx >= 1
    np.testing.assert_array_equal(binary_patch_score(edge)[1], [0.0, 0.0])


def test_newest_is_by_arrival_at_equal_timestamps_and_a_refired_pixel_counts_once():
    """All events at one instant: the pixels outside the quadrant came first, so the newest 25
    distinct pixels are the quadrant's, however often one of its pixels fired; and a pixel that
    fired long ago and again is as new as its latest event."""
    quadrant = place((20, 15))
    outside = [(20 + dx, 15 + dy, 1) for dx in range(-4, 0) for dy in range(-4, 5)]
    refired = [tuple(quadrant[3][["x", "y", "p"]])] * 4  # one pixel of the quadrant, 4 times
    stream = np.concatenate([events(outside), quadrant[:5], events(refired), quadrant[5:]])
    stream["t"] = 1_000
    det = EHarrisDetector(EHarrisConfig(queue_size=len(QUADRANT), threshold=10.0), W, H)
    assert det.detect(stream)[0][-1]
    # Counting events, not pixels, the newest 25 would miss 3 of the quadrant's oldest pixels
    # and take 3 of the band's: below the threshold then.
    assert score(quadrant_patch()) > 10.0
    patch = quadrant_patch()
    for e in quadrant[:3]:
        patch[e["y"] - 11, e["x"] - 16] = False
    for x, y, _ in outside[-3:]:
        patch[y - 11, x - 16] = True
    assert score(patch) < 10.0
    # A pixel beside the vertex fires first, the band, the rest of the quadrant, then it again:
    # by its first event it would be older than the band, the newest 25 missing it.
    beside = quadrant[-2]
    assert (beside["x"], beside["y"]) == (21, 15)
    rest = quadrant[:-2]
    stream = np.concatenate([quadrant[-2:-1], events(outside), rest, quadrant[-2:]])
    stream["t"] = 2_000
    det.reset()
    assert det.detect(stream)[0][-1]
    patch = quadrant_patch()
    patch[4, 5] = False
    patch[outside[-1][1] - 11, outside[-1][0] - 16] = True
    assert score(patch) < 10.0


def reference_eharris(ev, n, threshold, k):
    """eHarris from its definition: per polarity the latest arrival of each pixel; an event
    away from the border whose patch holds n pixels scores its newest n (numpy)."""
    seq = np.zeros((2, H, W), np.int64)
    is_corner, points = np.zeros(ev.size, bool), []
    for i, e in enumerate(ev):
        x, y, p = int(e["x"]), int(e["y"]), int(e["p"])
        seq[p, y, x] = i + 1
        if not (4 <= x < W - 4 and 4 <= y < H - 4):
            continue
        patch = seq[p, y - 4 : y + 5, x - 4 : x + 5]
        if np.count_nonzero(patch) < n:
            continue
        binary = patch >= np.sort(patch, axis=None)[-n]
        if score(binary, k) > threshold:
            is_corner[i] = True
            points.append(np.array([x, y]) + meeting_point(binary))
    return is_corner, np.array(points).reshape(-1, 2)


@pytest.mark.parametrize(("n", "threshold", "k"), [(3, 0.2, 0.06), (12, 1.0, 0.02)])
def test_every_event_of_a_stream_against_the_definition(n, threshold, k):
    """Both polarities in a corner of the frame (two borders), over several calls: every
    event's decision and position as the definition gives them, whatever the selection's
    cached bounds carried from the earlier events."""
    rng = np.random.default_rng(n)
    m = 700
    ev = np.zeros(m, dtype=EVENT_DTYPE)
    ev["t"] = np.arange(m)
    ev["x"] = W - 1 - rng.integers(0, 14, m)
    ev["y"] = rng.integers(0, 12, m)
    ev["p"] = rng.random(m) < 0.6
    expected, points = reference_eharris(ev, n, threshold, k)
    assert 0.05 < expected.mean() < 0.95
    det = EHarrisDetector(EHarrisConfig(queue_size=n, threshold=threshold, harris_k=k), W, H)
    got = [det.detect(ev[a:b]) for a, b in ((0, 250), (250, 251), (251, m))]
    np.testing.assert_array_equal(np.concatenate([g[0] for g in got]), expected)
    np.testing.assert_allclose(np.concatenate([g[1] for g in got]), points, atol=1e-9)
