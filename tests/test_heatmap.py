"""The corner heat-map against direct numpy computations: sub-pixel splats, the exact threshold,
reads through a motion, shifts at every border, the flush and the cap across shifts."""

import numpy as np
import pytest

from ebvs_gym.perception import HeatMapConfig
from ebvs_gym.perception.heatmap import CornerHeatMap, _least_reaching

W, H = 64, 48  # W != H: a swapped axis shows
ALPHA, SIGMA_SQ, RADIUS = 0.15, 10.0, 15
TINY = float(np.finfo(np.float32).tiny)


def splat(cx, cy, centre_x=None, centre_y=None, alpha=ALPHA, width=W, height=H):
    """One splat by hand: the window is the integer pixels within RADIUS of (cx, cy), the
    Gaussian centred at (centre_x, centre_y) (the event's position, quantised)."""
    centre_x = cx if centre_x is None else centre_x
    centre_y = cy if centre_y is None else centre_y
    yy, xx = np.mgrid[0:height, 0:width]
    inside = (np.abs(xx - cx) <= RADIUS) & (np.abs(yy - cy) <= RADIUS)
    d2 = (xx - centre_x) ** 2 + (yy - centre_y) ** 2
    return inside * alpha * np.exp(-0.5 * d2 / SIGMA_SQ)


def translated(img, dx, dy):
    """``img`` moved by whole pixels (dx, dy), zeros where it comes from outside the frame."""
    out = np.zeros_like(img)
    h, w = img.shape
    out[max(dy, 0) : h + min(dy, 0), max(dx, 0) : w + min(dx, 0)] = img[
        max(-dy, 0) : h + min(-dy, 0), max(-dx, 0) : w + min(-dx, 0)
    ]
    return out


def translation(dx, dy):
    return np.array([[1.0, 0.0, dx], [0.0, 1.0, dy]])


@pytest.mark.parametrize(
    ("x", "y", "centre"),
    [
        (30.25, 20.375, (30.25, 20.375)),  # multiples of 1/8 px: exact
        (30.45, 20.0, (30.5, 20.0)),  # rounds up to the window's half pixel
        (29.55, 20.0, (29.5, 20.0)),  # ... and down to the other half
        (30.0, 19.6, (30.0, 19.625)),  # y only
    ],
)
def test_subpixel_splat_is_the_gaussian_at_the_eighth_pixel(x, y, centre):
    """A splat off the pixel grid is the Gaussian centred at the event's position quantised to
    1/8 px, over the window of the nearest pixel."""
    hm = CornerHeatMap(HeatMapConfig(), W, H)
    hm.add([x], [y], [0])
    cx, cy = int(np.floor(x + 0.5)), int(np.floor(y + 0.5))
    np.testing.assert_allclose(hm.image(0), splat(cx, cy, *centre), rtol=1e-5, atol=1e-9)


def test_a_peak_exactly_at_the_threshold_counts():
    """Peaks are at or above the threshold: one splat of 0.5 (read when it lands, undecayed:
    exactly 0.5) with a threshold of 0.5 is one, with a threshold just above it none."""
    cfg = HeatMapConfig(alpha=0.5, peak_threshold=0.5)
    hm = CornerHeatMap(cfg, W, H)
    hm.add([20.0], [30.0], [0])
    assert hm.max_value(0) == 0.5
    pts, vals = hm.peaks(0)
    np.testing.assert_array_equal(pts, [[20.0, 30.0]])
    np.testing.assert_array_equal(vals, [0.5])
    above = CornerHeatMap(HeatMapConfig(alpha=0.5, peak_threshold=0.5000001), W, H)
    above.add([20.0], [30.0], [0])
    assert above.peaks(0)[0].shape == (0, 2)


@pytest.mark.parametrize("affine", [None, translation(0.0, 0.0)])
def test_a_threshold_passed_to_peaks_replaces_the_configs(affine):
    """``peaks(t, affine, threshold)`` uses the threshold it is given, either way from the
    config's: splats of 0.45 and 0.3 with the config's 0.7 give no peak, with 0.4 the
    first, with 0.2 both; and the config's at or below 0.45 with 0.5 passed, none."""
    hm = CornerHeatMap(HeatMapConfig(alpha=0.15, peak_threshold=0.7), W, H)
    hm.add([20.0] * 3 + [50.0] * 2, [15.0] * 3 + [35.0] * 2, [0] * 5)
    assert hm.peaks(0, affine)[0].shape == (0, 2)
    np.testing.assert_allclose(hm.peaks(0, affine, 0.4)[0], [[20.0, 15.0]], atol=1e-9)
    np.testing.assert_allclose(hm.peaks(0, affine, 0.2)[0], [[20.0, 15.0], [50.0, 35.0]], atol=1e-9)
    low = CornerHeatMap(HeatMapConfig(alpha=0.15, peak_threshold=0.2), W, H)
    low.add([20.0] * 3, [15.0] * 3, [0] * 3)
    assert len(low.peaks(0, affine)[0]) == 1
    assert low.peaks(0, affine, 0.5)[0].shape == (0, 2)


def test_no_peaks_is_an_empty_k_by_2_array_on_every_path():
    """Empty, below the threshold, and below it after a move: (0, 2) points and (0,) values."""
    hm = CornerHeatMap(HeatMapConfig(), W, H)
    results = [hm.peaks(0), hm.peaks(0, translation(2.0, 1.0))]
    hm.add([20.0] * 3, [15.0] * 3, [0] * 3)  # 0.45 < 0.7
    results += [hm.peaks(0), hm.peaks(0, translation(2.0, 1.0))]
    for pts, vals in results:
        assert pts.shape == (0, 2) and vals.shape == (0,)


def test_peaks_read_through_a_motion_leave_the_map_in_place():
    """peaks(t, affine) finds the peaks of the map moved by the affine, with the decayed
    values; the stored map does not move."""
    hm = CornerHeatMap(HeatMapConfig(), W, H)
    hm.add([20.0] * 6 + [50.0] * 7, [15.0] * 6 + [35.0] * 7, [0] * 13)
    pts, vals = hm.peaks(100_000, translation(3.0, -2.0))
    np.testing.assert_allclose(pts, [[53.0, 33.0], [23.0, 13.0]], atol=1e-9)
    np.testing.assert_allclose(vals, np.array([1.05, 0.9]) * np.exp(-0.06), rtol=1e-5)
    pts, _ = hm.peaks(100_000)
    np.testing.assert_allclose(pts, [[50.0, 35.0], [20.0, 15.0]], atol=1e-9)


def test_image_read_through_a_half_pixel_motion_interpolates_linearly():
    hm = CornerHeatMap(HeatMapConfig(), W, H)
    hm.add([30.0], [20.0], [0])
    ref = splat(30, 20)
    moved = hm.image(0, translation(0.5, 0.0))
    expected = ref.copy()
    expected[:, 1:] = 0.5 * (ref[:, 1:] + ref[:, :-1])
    np.testing.assert_allclose(moved[:, 1:], expected[:, 1:], rtol=1e-3, atol=1e-7)


@pytest.mark.parametrize(("dx", "dy"), [(-9, 0), (9, 0), (0, -7), (0, 7), (-5, 6)])
def test_shift_drops_what_leaves_each_border(dx, dy):
    """Splats by every border, moved out by (dx, dy) and back: what left the frame is gone, and
    nothing comes in from outside it."""
    hm = CornerHeatMap(HeatMapConfig(decay_rate_per_s=0.0), W, H)
    spots = [(3, 24), (W - 4, 20), (30, 2), (34, H - 3)]
    hm.add([float(x) for x, _ in spots], [float(y) for _, y in spots], [0] * 4)
    ref = sum(splat(x, y) for x, y in spots)
    hm.shift(10_000, translation(dx, dy))
    np.testing.assert_allclose(hm.image(10_000), translated(ref, dx, dy), rtol=1e-5, atol=1e-9)
    hm.shift(20_000, translation(-dx, -dy))
    back = translated(translated(ref, dx, dy), -dx, -dy)
    np.testing.assert_allclose(hm.image(20_000), back, rtol=1e-5, atol=1e-9)
    assert (back != ref).any()  # something did leave


def test_shift_flushes_values_below_the_float32_floor_of_a_renormalisation():
    """A shift folds the decay into the stored map and sets to 0 what is at or below
    FLT_MIN / 1e-12 there: after 0.49 s at 100/s the tail of a splat beyond d^2 = 176 px^2."""
    cfg = HeatMapConfig(decay_rate_per_s=100.0)
    hm = CornerHeatMap(cfg, W, H)
    hm.add([30.0], [20.0], [0])
    hm.shift(490_000, translation(0.0, 0.0))
    expected = splat(30, 20) * np.exp(-49.0)
    floor = TINY / 1e-12
    ratio = expected[expected > 0] / floor
    assert not (np.abs(np.log(ratio)) < 0.05).any()  # no pixel within 5 % of the floor
    kept = expected > floor
    assert 100 < kept.sum() < (expected > 0).sum()
    img = hm.image(490_000)
    np.testing.assert_array_equal(img > 0, kept)
    np.testing.assert_allclose(img[kept], expected[kept], rtol=1e-4)


def test_running_maximum_after_a_shift_is_the_map_maximum():
    """After a shift the maximum is that of the moved map (the part left in frame), and the cap
    still holds for the splats that follow."""
    hm = CornerHeatMap(HeatMapConfig(), W, H)
    hm.add([2.0] * 10 + [40.0] * 4, [10.0] * 10 + [30.0] * 4, [0] * 14)
    assert hm.max_value(0) == pytest.approx(1.5, rel=1e-6)
    hm.shift(200_000, translation(-5.0, 0.0))  # the strong splat's centre leaves the frame
    left_max = max(0.6, 1.5 * np.exp(-0.5 * 9 / SIGMA_SQ))  # (-3, 10): column 0 is 3 px off
    expected = left_max * np.exp(-0.6 * 0.2)
    assert hm.max_value(200_000) == pytest.approx(expected, rel=1e-5)
    assert hm.image(200_000).max() == pytest.approx(expected, rel=1e-5)
    hm.add([40.0] * 40, [30.0] * 40, [200_000] * 40)  # 0.6 e^-0.12 + 6.0 > 2.8
    assert hm.max_value(200_000) == pytest.approx(2.8, rel=1e-6)
    assert hm.image(200_000).max() == pytest.approx(2.8, rel=1e-6)


def test_an_empty_map_stays_empty_across_shifts():
    hm = CornerHeatMap(HeatMapConfig(), W, H)
    hm.shift(10_000, translation(3.0, 1.0))
    assert hm.empty and hm.max_value(10_000) == 0.0 and hm.peaks(10_000)[0].shape == (0, 2)
    hm.add([20.0] * 6, [15.0] * 6, [10_000] * 6)
    assert hm.max_value(10_000) == pytest.approx(0.9, rel=1e-6)


def test_least_reaching_value_when_the_quotient_overshoots():
    """The threshold's least stored value below 1, also where the float32 quotient threshold /
    scale rounds past it (about one pair in 17)."""
    rng = np.random.default_rng(5)
    scales = rng.uniform(0.5, 1.0, 300).astype(np.float32)
    thresholds = (scales * rng.uniform(0.2, 0.9, 300)).astype(np.float32)
    overshoots = 0
    for threshold, scale in zip(thresholds, scales, strict=True):
        quotient = np.float32(threshold / scale)
        overshoots += bool(np.nextafter(quotient, np.float32(0)) * scale >= threshold)
        g = _least_reaching(threshold, scale)
        assert g * scale >= threshold > np.nextafter(g, np.float32(0)) * scale
    assert overshoots > 5


def parabola_vertex(lo, c, hi):
    """The offset of the vertex of the parabola through (-1, lo), (0, c), (1, hi)."""
    return 0.5 * (lo - hi) / (lo + hi - 2.0 * c)


def test_subpixel_refinement_inside_the_frame_is_the_parabola_vertex():
    hm = CornerHeatMap(HeatMapConfig(), W, H)
    hm.add([30.25] * 6, [20.375] * 6, [0] * 6)
    ref = 6 * splat(30, 20, 30.25, 20.375)
    pts, _ = hm.peaks(0)
    expected_x = 30 + parabola_vertex(ref[20, 29], ref[20, 30], ref[20, 31])
    expected_y = 20 + parabola_vertex(ref[19, 30], ref[20, 30], ref[21, 30])
    np.testing.assert_allclose(pts, [[expected_x, expected_y]], atol=1e-4)
    assert 30.1 < expected_x < 30.5 and 20.1 < expected_y < 20.5  # it did move


@pytest.mark.parametrize(
    ("x", "y", "peak"),
    [
        (0.25, 20.0, (0.0, 20.0)),  # left
        (W - 1.25, 20.0, (W - 1.0, 20.0)),  # right
        (30.0, 0.25, (30.0, 0.0)),  # top
        (30.0, H - 1.25, (30.0, H - 1.0)),  # bottom
    ],
)
def test_a_peak_on_a_border_is_not_refined(x, y, peak):
    """No 3 x 3 neighbourhood on the frame's border: the peak is its pixel, on each of the four
    edges (the splat's centre a quarter pixel inside), and its splat is clipped there."""
    hm = CornerHeatMap(HeatMapConfig(), W, H)
    hm.add([x] * 6, [y] * 6, [0] * 6)
    cx, cy = int(np.floor(x + 0.5)), int(np.floor(y + 0.5))
    np.testing.assert_allclose(hm.image(0), 6 * splat(cx, cy, x, y), rtol=1e-5, atol=1e-9)
    pts, _ = hm.peaks(0)
    np.testing.assert_array_equal(pts, [peak])


def test_peaks_within_half_a_window_count_once_the_stronger():
    """Two sharp peaks (sigma 1 px) 5 px apart are one (window 10: reach 5), the stronger
    (6 splats against 5), first or second in raster order; 6 px apart they are two, strongest
    first, along x and along y."""
    cfg = HeatMapConfig(sigma_sq_px2=1.0, subpixel=False)
    for dx, dy in ((5, 0), (6, 0), (0, 5), (0, 6)):
        for first, second in ((6, 5), (5, 6)):
            hm = CornerHeatMap(cfg, W, H)
            xs = [20.0] * first + [20.0 + dx] * second
            ys = [15.0] * first + [15.0 + dy] * second
            hm.add(xs, ys, [0] * (first + second))
            pts, vals = hm.peaks(0)
            a, b = [20.0, 15.0], [20.0 + dx, 15.0 + dy]
            strong, weak = (a, b) if first > second else (b, a)
            expected = [strong] if max(dx, dy) <= 5 else [strong, weak]
            np.testing.assert_array_equal(pts, expected, err_msg=f"{dx, dy, first, second}")
            assert vals[0] == pytest.approx(0.9, rel=1e-4)


def test_decay_is_exact_however_often_the_map_is_read_or_shifted():
    """k reads or k identity shifts in 0.5 s, then a refresh: the centre is 0.15 e^(-0.3) +
    0.15, as with no read between: reading changes nothing, a shift folds the decay in once."""
    maps = [CornerHeatMap(HeatMapConfig(), W, H) for _ in range(3)]
    for hm in maps:
        hm.add([30.0], [20.0], [0])
    for t in range(10_000, 500_000, 10_000):
        maps[1].image(t)
        maps[1].peaks(t)
        maps[2].shift(t, translation(0.0, 0.0))
    for hm in maps:
        hm.add([30.0], [20.0], [500_000])
        assert hm.image(500_000)[20, 30] == pytest.approx(0.15 * np.exp(-0.3) + 0.15, rel=1e-6)
        assert hm.max_value(500_000) == pytest.approx(0.15 * np.exp(-0.3) + 0.15, rel=1e-6)


def test_decay_then_refresh_across_a_renormalisation():
    """After 0.3 s at 100/s the old splat is e^-30 < 1e-12 of itself: the refresh renormalises
    the stored map, and both splats still read exactly."""
    hm = CornerHeatMap(HeatMapConfig(decay_rate_per_s=100.0), W, H)
    hm.add([15.0] * 4, [20.0] * 4, [0] * 4)
    hm.add([45.0] * 4, [24.0] * 4, [300_000] * 4)
    img = hm.image(300_000)
    assert img[20, 15] == pytest.approx(0.6 * np.exp(-30.0), rel=1e-5)
    assert img[24, 45] == pytest.approx(0.6, rel=1e-6)
    later = hm.image(310_000)
    assert later[20, 15] == pytest.approx(0.6 * np.exp(-31.0), rel=1e-5)
    assert later[24, 45] == pytest.approx(0.6 * np.exp(-1.0), rel=1e-6)
