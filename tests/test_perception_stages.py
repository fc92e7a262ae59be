"""Each perception stage alone, on hand-made inputs with known answers."""

import cv2
import numpy as np
import pytest

from ebvs_gym.events import EVENT_DTYPE
from ebvs_gym.perception import (
    EHarrisConfig,
    FilterConfig,
    HeatMapConfig,
    LuvHarrisConfig,
    TrackingConfig,
)
from ebvs_gym.perception.eharris import EHarrisDetector, binary_patch_score
from ebvs_gym.perception.filters import NoiseFilter
from ebvs_gym.perception.heatmap import CornerHeatMap, _least_reaching, _window_maxima
from ebvs_gym.perception.luvharris import LuvHarrisDetector
from ebvs_gym.perception.sae import SurfaceOfActiveEvents
from ebvs_gym.perception.save import (
    CENTROID_LEVEL,
    CORNER_LEVEL,
    DESIRED_LEVEL,
    Contiguity,
    SaveSurface,
)
from ebvs_gym.perception.tracking import CornerTracker, directed_distance

W, H = 64, 48


def events(rows):
    """EVENT_DTYPE array from (t, x, y, p) rows."""
    out = np.zeros(len(rows), dtype=EVENT_DTYPE)
    for i, (t, x, y, p) in enumerate(rows):
        out[i] = (t, x, y, p)
    return out


# -- noise filter -------------------------------------------------------------------------------
def test_filter_needs_same_polarity_support_within_the_window():
    f = NoiseFilter(FilterConfig(support_window_us=1000, min_support=3), W, H)
    ev = events(
        [
            (100, 10, 10, 1),  # alone: 0 supporting pixels
            (200, 11, 10, 1),  # 1 (10,10)
            (300, 10, 11, 0),  # the other polarity: 0
            (400, 10, 11, 1),  # (10,10), (11,10): 2
            (500, 10, 11, 1),  # itself too: 3 -> passes
            (1450, 11, 10, 1),  # (10,10) fired 1350 us ago: (11,10), (10,11): 2
            (1460, 11, 11, 1),  # (11,10), (10,11): 2 ... and itself never: fails
            (1470, 11, 11, 1),  # 3 -> passes
        ]
    )
    np.testing.assert_array_equal(f.apply(ev), [0, 0, 0, 0, 1, 0, 0, 1])


def test_filter_masks_configured_and_fast_pixels():
    cfg = FilterConfig(
        hot_pixels=((5, 5),), hot_pixel_rate_hz=50.0, hot_pixel_window_us=1_000_000, min_support=1
    )
    f = NoiseFilter(cfg, W, H)
    # A pixel firing at 1 kHz, supported by a busy neighbour: passes until its rate is hot.
    t = np.arange(1, 2001) * 1000
    busy = events([(ti, 20 + (i % 2), 20, 1) for i, ti in enumerate(t)])
    keep = f.apply(busy)
    assert keep[1:40].all() and not keep[-100:].any()  # the first has no support yet
    assert f.hot_mask[20, 20] and f.hot_mask[20, 21] and f.hot_mask[5, 5]
    assert not f.apply(events([(3_000_000, 5, 5, 1), (3_000_001, 5, 5, 1)])).any()
    for pixel in ((W, 0), (0, H)):
        with pytest.raises(ValueError, match=rf"hot_pixels has \({pixel[0]}, {pixel[1]}\) outside"):
            NoiseFilter(FilterConfig(hot_pixels=(pixel,)), W, H)
    NoiseFilter(FilterConfig(hot_pixels=((W - 1, H - 1),)), W, H)  # the last pixel is on it


def test_filter_counts_hot_events_over_calls_and_forgets_them_on_reset():
    cfg = FilterConfig(hot_pixel_rate_hz=50.0, hot_pixel_window_us=1_000_000, min_support=1)
    f = NoiseFilter(cfg, W, H)
    assert f.n_hot_events == 0
    t = np.arange(80) * 1000  # 80 events in 80 ms: the 51st on are hot
    f.apply(events([(ti, 7, 9, 0) for ti in t[:60]]))
    f.apply(events([(ti, 7, 9, 0) for ti in t[60:]]))
    assert f.n_hot_events == 30
    f.reset()
    assert f.n_hot_events == 0 and not f.hot_mask[9, 7]


def test_filter_supports_events_at_the_sensor_s_last_column_and_row():
    f = NoiseFilter(FilterConfig(min_support=2), W, H)
    corner = [(1_000, W - 1, H - 1, 1), (1_100, W - 2, H - 1, 1), (1_200, W - 1, H - 2, 1)]
    corner += [(1_300, W - 1, H - 1, 1), (1_400, 0, 0, 1)]
    # The third has two supporters, the fourth its own pixel and both others; (0, 0) none.
    assert f.apply(events(corner)).tolist() == [False, False, True, True, False]


def test_filter_hot_pixel_is_released_once_a_quiet_window_has_passed():
    cfg = FilterConfig(hot_pixel_rate_hz=50.0, hot_pixel_window_us=1_000_000, min_support=1)
    f = NoiseFilter(cfg, W, H)
    # One call: 100 events in window 0 (hot from the 51st), 10 in window 1 (the previous
    # window was hot), 10 in window 3 (the previous window was quiet). A pixel supports itself
    # from its second event on (the masked ones do not count).
    t = np.concatenate(
        [np.arange(100) * 5_000, 1_000_000 + np.arange(10) * 5_000, 3_200_000 + np.arange(10)]
    )
    keep = f.apply(events([(ti, 20, 20, 1) for ti in t]))
    i = np.arange(120)
    np.testing.assert_array_equal(keep, ((i >= 1) & (i < 50)) | (i >= 111))
    assert not f.hot_mask[20, 20]


def _edge_hot_pixel_and_noise(t0, seed):
    """An edge (three events a pixel), two pixels at 1 kHz for 0.2 s and shot noise, from t0."""
    rng = np.random.default_rng(seed)
    edge = [(t0 + 300 * i + 50 * k, 10 + i, 10, 1) for i in range(20) for k in range(3)]
    hot = [(t0 + 500 * i, 30 + i % 2, 30, 0) for i in range(400)]
    noise = [
        (t0 + int(rng.integers(0, 200_000)), *rng.integers(0, (W, H)), rng.integers(0, 2))
        for _ in range(300)
    ]
    return np.sort(events(edge + hot + noise), order="t", kind="stable")


@pytest.mark.parametrize("epoch_us", [0, 1_700_000_000_000_000])
def test_filter_state_is_exact_across_long_gaps_and_its_rebases(epoch_us):
    """Its int32 state counts time from a base moved along: after gaps of 20 and 40 minutes
    (one batch spanning 2^31 us) each burst is filtered as by a fresh filter; across a move of
    the base, as in one call."""
    cfg = FilterConfig(hot_pixel_rate_hz=50.0, hot_pixel_window_us=1_000_000, min_support=2)
    starts = [epoch_us, epoch_us + 1_200_000_000, epoch_us + 3_600_000_000]
    bursts = [_edge_hot_pixel_and_noise(t0, i) for i, t0 in enumerate(starts)]
    fresh = np.concatenate([NoiseFilter(cfg, W, H).apply(b) for b in bursts])
    assert 0.1 < fresh.mean() < 0.5
    np.testing.assert_array_equal(NoiseFilter(cfg, W, H).apply(np.concatenate(bursts)), fresh)
    # A stream crossing the time where the base must move, in one call and in two.
    stream = _edge_hot_pixel_and_noise(epoch_us + 2**30 - 3_000, 7)  # the edge across 2^30
    cut = int(np.searchsorted(stream["t"], epoch_us + 2**30 + 1))
    one = NoiseFilter(cfg, W, H).apply(stream)
    two = NoiseFilter(cfg, W, H)
    two.apply(events([(epoch_us, 0, 0, 1)]))  # the base at epoch_us
    np.testing.assert_array_equal(
        np.concatenate([two.apply(stream[:cut]), two.apply(stream[cut:])]), one
    )
    assert 0 < cut < stream.size and one[cut:].any() and one[:cut].any()


def test_filter_hot_pixel_windows_lie_at_fixed_multiples_of_their_length():
    """60 events in each of [0.5, 0.9) s and [1.0, 1.4) s at a limit of 100 a window: within the
    windows [0, 1) and [1, 2) s never hot, though 120 fall within one window's length."""
    cfg = FilterConfig(hot_pixel_rate_hz=100.0, hot_pixel_window_us=1_000_000, min_support=1)
    t = np.concatenate([500_000 + np.arange(60) * 6_000, 1_000_000 + np.arange(60) * 6_000])
    f = NoiseFilter(cfg, W, H)
    keep = f.apply(events([(ti, 20, 20, 1) for ti in t]))
    # Each batch's first event lacks support (its pixel quiet for over 20 ms), no event is hot.
    assert keep.dtype == np.bool_ and f.n_hot_events == 0
    np.testing.assert_array_equal(np.flatnonzero(~keep), [0, 60])


def test_filter_drops_a_lone_event_alone_and_remembers_it():
    f = NoiseFilter(FilterConfig(min_support=1), W, H)
    assert f.apply(events([(1_000, 40, 30, 1)])).tolist() == [False]  # nothing fired before
    assert f.apply(events([(1_500, 41, 30, 1)])).tolist() == [True]  # the first supports it


def test_filter_off_passes_everything():
    f = NoiseFilter(FilterConfig(enabled=False), W, H)
    assert f.apply(events([(1, 3, 3, 0), (2, 40, 30, 1)])).all()


# -- SAE ----------------------------------------------------------------------------------------
def test_time_surface_is_exponential_in_the_age():
    sae = SurfaceOfActiveEvents(W, H)
    sae.update(events([(1000, 2, 3, 1), (4000, 5, 6, 0), (7000, 2, 3, 0)]))
    ts = sae.time_surface(10_000, tau_us=3000.0)
    assert ts.dtype == np.float32 and ts.shape == (H, W)
    np.testing.assert_allclose(ts[3, 2], np.exp(-1.0), rtol=1e-6)
    np.testing.assert_allclose(ts[6, 5], np.exp(-2.0), rtol=1e-6)
    assert ts[0, 0] < 1e-37 and np.count_nonzero(ts > 1e-37) == 2  # never fired
    assert sae.per_polarity[1, 3, 2] == 1000 and sae.latest[3, 2] == 7000
    u8 = sae.time_surface_u8(10_000, 3000.0)
    assert u8[3, 2] == round(255 * np.exp(-1.0)) and u8.dtype == np.uint8 and u8[0, 0] == 0


def test_time_surface_u8_is_the_surface_times_255_rounded_at_every_age():
    sae = SurfaceOfActiveEvents(W, H)
    times = np.arange(0, 9000, 150)  # a row of pixels fired 150 us apart
    sae.update(events([(int(t), int(k), 7, 1) for k, t in enumerate(times)]))
    row = sae.time_surface(9000, 2000.0)[7, : len(times)]
    u8 = sae.time_surface_u8(9000, 2000.0)[7, : len(times)]
    np.testing.assert_array_equal(u8, np.rint(255.0 * row.astype(np.float64)))
    assert u8.min() == 3 and u8.max() == 237  # 4.5 to 0.075 time constants old


# -- eHarris ------------------------------------------------------------------------------------
def _reference_score(patch, k=0.04):
    """Direct 5 x 5 Sobel correlation, Gaussian window, det - k tr^2, as the paper writes it."""
    s, d = np.array([1, 4, 6, 4, 1.0]), np.array([-1, -2, 0, 2, 1.0])
    gx = np.outer(s, d) / 12.0
    p = patch.astype(float)
    ix = np.array([[(p[i : i + 5, j : j + 5] * gx).sum() for j in range(5)] for i in range(5)])
    iy = np.array([[(p[i : i + 5, j : j + 5] * gx.T).sum() for j in range(5)] for i in range(5)])
    g = np.exp(-0.5 * (np.arange(5) - 2.0) ** 2)
    w = np.outer(g, g) / np.outer(g, g).sum()
    a, b, c = (w * ix * ix).sum(), (w * ix * iy).sum(), (w * iy * iy).sum()
    return a * c - b * b - k * (a + c) ** 2


def test_patch_score_matches_the_direct_formula_and_classifies():
    rng = np.random.default_rng(0)
    for _ in range(20):
        patch = rng.random((9, 9)) < 0.3
        assert binary_patch_score(patch)[0] == pytest.approx(_reference_score(patch), rel=1e-9)
    band = np.zeros((9, 9), bool)
    band[:, 4:6] = True
    ell = np.zeros((9, 9), bool)
    ell[4:6, 4:] = ell[4:, 4:6] = True
    assert binary_patch_score(band)[0] < 0 < 5.0 < binary_patch_score(ell)[0]
    quadrant = np.zeros((9, 9), bool)
    quadrant[6:, 6:] = True  # its corner at the pixel boundary 1.5 px right of and below centre
    np.testing.assert_allclose(binary_patch_score(quadrant)[1], [1.5, 1.5], atol=0.05)
    with pytest.raises(ValueError, match="9 x 9"):
        binary_patch_score(np.zeros((5, 5)))


def test_eharris_scores_the_newest_n_pixels_of_the_polarity():
    rng = np.random.default_rng(1)
    cfg = EHarrisConfig(queue_size=20, threshold=2.0, localize=False)
    outcomes = set()
    for trial in range(60):
        det = EHarrisDetector(cfg, W, H)
        # Older events everywhere in the patch, then newer ones, then the other polarity's.
        pix = rng.choice(81, size=50)
        rows = [(i + 1, 20 + q % 9 - 4, 20 + q // 9 - 4, 1) for i, q in enumerate(pix)]
        rows += [(100 + i, 20 + q % 9 - 4, 20 + q // 9 - 4, 0) for i, q in enumerate(pix[:30])]
        rows.append((200, 20, 20, 1))
        is_corner, _ = det.detect(events(rows))
        # The reference: the 20 distinct pixels whose latest ON event is newest.
        latest = {}
        for t, x, y, p in rows:
            if p == 1:
                latest[(x, y)] = t
        newest = sorted(latest, key=latest.get)[-20:]
        patch = np.zeros((9, 9), bool)
        for x, y in newest:
            patch[y - 16, x - 16] = True
        expected = len(latest) >= 20 and _reference_score(patch) > 2.0
        assert is_corner[-1] == expected, trial
        outcomes.add(bool(expected))
    assert outcomes == {True, False}  # both branches exercised


def test_eharris_skips_the_border_and_unfilled_patches():
    ell = [
        (0, 0),
        (1, 0),
        (2, 0),
        (3, 0),
        (0, 1),
        (1, 1),
        (2, 1),
        (3, 1),
        (0, 2),
        (1, 2),
        (0, 3),
        (1, 3),
    ]  # a thick L with its corner at the patch centre
    cfg = EHarrisConfig(queue_size=len(ell), threshold=5.0)
    patch = np.zeros((9, 9), bool)
    for dx, dy in ell:
        patch[4 + dy, 4 + dx] = True
    assert binary_patch_score(patch)[0] > 5.0
    for origin, expected in (((20, 20), True), ((3, 20), False), ((20, 44), False)):
        det = EHarrisDetector(cfg, W, H)
        rows = [(i + 1, origin[0] + dx, origin[1] + dy, 1) for i, (dx, dy) in enumerate(ell)]
        rows.append((100, origin[0], origin[1], 1))
        is_corner, _ = det.detect(events(rows))
        assert is_corner[-1] == expected, origin
        assert not is_corner[: len(ell) - 1].any()  # unfilled patches are never scored


def _luvharris_reference(ev, size, depth, width=W, height=H):
    """A direct transcription of luvHarris's TOS update; yields the TOS before each event."""
    ref = np.zeros((height, width), dtype=np.int64)
    half, floor = size // 2, 255 - size * depth
    for x, y in zip(ev["x"].astype(int), ev["y"].astype(int), strict=True):
        yield ref
        centre = ref[y, x] if ref[y, x] >= floor else 0
        win = ref[max(y - half, 0) : y + half + 1, max(x - half, 0) : x + half + 1]
        win[win < floor] = 0
        win[win > centre] -= 1
        ref[y, x] = 255
    yield ref


def _events_near_the_borders(rng, n):
    """Time-ordered events in 12 x 10 px patches at the four corners of the sensor."""
    ev = np.zeros(n, dtype=EVENT_DTYPE)
    ev["t"] = np.arange(n)
    ev["x"] = np.where(rng.random(n) < 0.5, rng.integers(0, 12, n), rng.integers(W - 12, W, n))
    ev["y"] = np.where(rng.random(n) < 0.5, rng.integers(0, 10, n), rng.integers(H - 10, H, n))
    return ev


@pytest.mark.parametrize(("size", "depth"), [(5, 2), (7, 2), (9, 3), (15, 16)])
def test_luvharris_tos_update_rule(size, depth):
    """The TOS against a direct transcription of luvHarris's update, on random events at the
    sensor's borders (windows clipped on every side), for both row widths of the kernel."""
    det = LuvHarrisDetector(LuvHarrisConfig(tos_kernel_size=size, tos_depth=depth), W, H)
    ev = _events_near_the_borders(np.random.default_rng(3), 3000)
    det.detect(ev)
    *_, ref = _luvharris_reference(ev, size, depth)
    np.testing.assert_array_equal(det.tos, ref)
    assert len(np.unique(ref[ref > 0])) > 5  # ranks were exercised, not just 255s


def test_luvharris_looks_events_up_in_the_map_of_the_last_refresh():
    """Each event is a corner when cornerHarris of the TOS as of the last refresh instant (every
    period of event time, skipping empty periods) exceeds the threshold at its pixel, away from
    the border."""
    cfg = LuvHarrisConfig(tos_kernel_size=5, threshold=0.3, refresh_period_us=1_000)
    det = LuvHarrisDetector(cfg, W, H)
    rng = np.random.default_rng(4)
    n = 2000
    ev = np.zeros(n, dtype=EVENT_DTYPE)
    # 0-4 ms, nothing in 4-8.5 ms, 8.5-12.5 ms.
    ev["t"] = np.concatenate(
        [np.sort(rng.integers(0, 4_000, n // 2)), np.sort(rng.integers(8_500, 12_500, n // 2))]
    )
    ev["x"] = rng.integers(0, 24, n)  # up to the left and top borders
    ev["y"] = rng.integers(0, 20, n)
    is_corner, positions = det.detect(ev)
    score, expected, n_refreshes = np.zeros((H, W), np.float32), np.zeros(n, bool), 0
    next_us = (int(ev["t"][0]) // 1_000 + 1) * 1_000
    m = det.support
    for i, tos in enumerate(_luvharris_reference(ev, 5, cfg.tos_depth)):
        if i == n:
            break
        t, x, y = int(ev["t"][i]), int(ev["x"][i]), int(ev["y"][i])
        if t >= next_us:
            score = cv2.cornerHarris(tos.astype(np.uint8), 5, 5, 0.04)
            next_us += ((t - next_us) // 1_000 + 1) * 1_000
            n_refreshes += 1
        expected[i] = m <= x < W - m and m <= y < H - m and score[y, x] > cfg.threshold
    assert n_refreshes == det.n_refreshes == 8  # at 1, 2, 3 ms; 8.5 ms (after the gap); 9-12 ms
    assert 0.05 < expected.mean() < 0.95
    np.testing.assert_array_equal(is_corner, expected)
    np.testing.assert_array_equal(positions, np.stack([ev["x"], ev["y"]], 1)[expected])


# -- heat-map -----------------------------------------------------------------------------------
def test_heatmap_splat_and_exact_decay():
    hm = CornerHeatMap(HeatMapConfig(), W, H)
    hm.add([30.0], [20.0], [1_000])
    img = hm.image(1_000)
    assert img[20, 30] == pytest.approx(0.15, rel=1e-6)
    assert img[20, 31] == pytest.approx(0.15 * np.exp(-0.5 / 10.0), rel=1e-6)
    assert img[20, 45] > 0 and img[20, 46] == 0  # the +-15 px window
    later = hm.image(1_000 + 250_000)
    assert later[20, 30] == pytest.approx(0.15 * np.exp(-0.6 * 0.25), rel=1e-6)
    assert hm.max_value(251_000) == pytest.approx(0.15 * np.exp(-0.15), rel=1e-6)


def test_heatmap_lazy_decay_and_cap_match_the_direct_update():
    cfg = HeatMapConfig(decay_rate_per_s=2.0)
    hm = CornerHeatMap(cfg, W, H)
    rng = np.random.default_rng(2)
    xs = rng.integers(20, 30, 400).astype(float)
    ys = rng.integers(20, 28, 400).astype(float)
    ts = np.sort(rng.integers(0, 1_000_000, 400))
    hm.add(xs, ys, ts)
    # The impl's algorithm, full-map: decay to the event, splat, rescale when above the cap.
    ref, t_prev = np.zeros((H, W)), 0
    yy, xx = np.mgrid[0:H, 0:W]
    for x, y, t in zip(xs, ys, ts, strict=True):
        ref *= np.exp(-2.0 * (t - t_prev) * 1e-6)
        t_prev = t
        inside = (np.abs(xx - x) <= 15) & (np.abs(yy - y) <= 15)
        ref += inside * 0.15 * np.exp(-0.5 * ((xx - x) ** 2 + (yy - y) ** 2) / 10.0)
        if ref.max() > 2.8:
            ref *= 2.8 / ref.max()
    assert ref.max() == pytest.approx(2.8)  # the cap was reached
    np.testing.assert_allclose(hm.image(int(ts[-1])), ref, rtol=1e-4, atol=1e-6)


def test_heatmap_splat_is_clipped_at_the_border():
    hm = CornerHeatMap(HeatMapConfig(), W, H)
    corners = [(0, 0), (W - 1, H - 1), (W - 1, 0)]
    hm.add([float(x) for x, _ in corners], [float(y) for _, y in corners], [0, 0, 0])
    yy, xx = np.mgrid[0:H, 0:W]
    ref = np.zeros((H, W))
    for x, y in corners:  # the windows do not overlap
        inside = (np.abs(xx - x) <= 15) & (np.abs(yy - y) <= 15)
        ref += inside * 0.15 * np.exp(-0.5 * ((xx - x) ** 2 + (yy - y) ** 2) / 10.0)
    img = hm.image(0)
    np.testing.assert_allclose(img, ref, rtol=1e-6)
    assert np.array_equal(img == 0, ref == 0)


@pytest.mark.parametrize("window", [3, 4, 9, 10, 17])
def test_heatmap_peak_test_is_opencv_dilation(window):
    """The window test on the candidates gives exactly the pixels equal to their dilation."""
    rng = np.random.default_rng(window)
    h = (rng.integers(0, 12, (H, W)) / 4.0).astype(np.float32)  # many ties
    dilated = cv2.dilate(h, np.ones((window, window), np.uint8))
    expected = np.nonzero((h == dilated) & (h >= 2.0))
    ys, xs = np.nonzero(h >= 2.0)  # raster order, as cv2.findNonZero
    got_x, got_y = _window_maxima(
        h, np.float32(1.0), xs.astype(np.int64), ys.astype(np.int64), window
    )
    assert expected[0].size > 20 and expected[0].size < ys.size // 2
    np.testing.assert_array_equal(got_y, expected[0])
    np.testing.assert_array_equal(got_x, expected[1])


def test_heatmap_peak_threshold_in_the_stored_map_is_exact():
    """The least stored value whose float32 product with the scale reaches the threshold."""
    rng = np.random.default_rng(4)
    for scale in np.concatenate([[1.0], 10.0 ** rng.uniform(-12, 0, 200)]).astype(np.float32):
        for threshold in (np.float32(0.7), np.float32(rng.uniform(1e-3, 10))):
            g = _least_reaching(threshold, scale)
            assert g * scale >= threshold > np.nextafter(g, np.float32(0)) * scale


def test_heatmap_renormalisation_leaves_no_subnormal_values():
    """An old splat shrinks by < 1e-12 per renormalisation: its faint tail is set to 0, not left
    to read as subnormal floats (390 pixels here without the flush)."""
    hm = CornerHeatMap(HeatMapConfig(), W, H)
    hm.add([50.0], [30.0], [0])
    hm.add(np.full(1500, 10.0), np.full(1500, 10.0), np.arange(1, 1501))  # 2 renormalisations
    img = hm.image(1500)
    assert img[10, 10] == pytest.approx(2.8, rel=1e-6) and img[30, 50] > 1e-35  # kept
    assert not np.any((img > 0) & (img < np.finfo(np.float32).tiny))


def test_heatmap_peaks_threshold_plateaus_and_subpixel():
    hm = CornerHeatMap(HeatMapConfig(), W, H)
    hm.add([10.0] * 7 + [45.0] * 6 + [10.0] * 4, [10.0] * 13 + [40.0] * 4, [0] * 17)
    pts, vals = hm.peaks(0)
    np.testing.assert_allclose(pts, [[10, 10], [45, 10]], atol=1e-9)  # 4 splats: below 0.7
    np.testing.assert_allclose(vals, [1.05, 0.9], rtol=1e-5)
    tied = CornerHeatMap(HeatMapConfig(), W, H)
    tied.add([30.0] * 5 + [31.0] * 5, [20.0] * 10, [0] * 10)
    pts, _ = tied.peaks(0)
    np.testing.assert_allclose(pts, [[30.5, 20.0]], atol=1e-6)  # one peak for the tie


def test_heatmap_shift_moves_the_map():
    hm = CornerHeatMap(HeatMapConfig(), W, H)
    hm.add([20.0] * 6, [15.0] * 6, [0] * 6)
    hm.shift(10_000, np.array([[1.0, 0.0, 3.0], [0.0, 1.0, -2.0]]))
    pts, vals = hm.peaks(10_000)
    np.testing.assert_allclose(pts, [[23.0, 13.0]], atol=1e-6)
    assert vals[0] == pytest.approx(0.9 * np.exp(-0.006), rel=1e-5)


class _AlwaysWarped(CornerHeatMap):
    """A heat-map that never takes the empty map's short cut."""

    empty = property(lambda self: False)


def test_heatmap_empty_map_skips_the_warp_exactly():
    """Shifts and peak searches of an empty map, then splats, give the warped map's every bit."""
    maps = [CornerHeatMap(HeatMapConfig(), W, H), _AlwaysWarped(HeatMapConfig(), W, H)]
    affine = np.array([[1.01, 0.02, 3.2], [-0.02, 1.01, -2.1]])
    for hm in maps:
        assert hm.peaks(0, affine)[0].size == 0
        for t in (10_000, 20_000):
            hm.shift(t, affine)
        assert hm.peaks(25_000, affine)[0].size == 0
        hm.add([20.0] * 6, [15.0] * 6, [30_000] * 6)
        hm.shift(40_000, affine)
    fast, warped = maps
    assert not fast.empty and CornerHeatMap(HeatMapConfig(), W, H).empty
    assert fast._g.tobytes() == warped._g.tobytes()
    assert fast._scale.tobytes() == warped._scale.tobytes()
    assert fast._t_ref.tobytes() == warped._t_ref.tobytes()
    for got, want in zip(fast.peaks(45_000, affine), warped.peaks(45_000, affine), strict=True):
        assert got.tobytes() == want.tobytes() and got.size > 0


# -- tracking -----------------------------------------------------------------------------------
def test_tracker_moving_average_and_gate():
    tr = CornerTracker(TrackingConfig(gate_px=5.0))
    tr.start(np.array([[10.0, 10.0], [30.0, 10.0]]), 0)
    used = tr.update(np.array([12.0, 31.0, 50.0]), np.array([10.0, 14.0, 10.0]))
    assert used == 2
    np.testing.assert_allclose(tr.corners, [[10.2, 10.0], [30.1, 10.4]])
    np.testing.assert_array_equal(tr.update_counts, [1, 1])


def test_tracker_check_outcomes():
    cfg = TrackingConfig(min_check_corner_events=4, min_corner_updates=1, recheck_speed_gain_s=0.1)
    tr = CornerTracker(cfg)
    corners = np.array([[10.0, 10.0], [40.0, 10.0]])
    tr.start(corners, 0)
    assert tr.check(corners, np.ones(2), None) == "skip"  # no corner events yet
    tr.update(np.array([10.0, 10.0, 40.0, 40.0]), np.array([10.0, 10.0, 10.0, 10.0]))
    assert tr.check(corners + 14.0 / np.sqrt(2), np.ones(2), None) == "pass"  # 14 px < 15
    tr.update(np.array([10.0, 10.0, 40.0, 40.0]), np.array([10.0, 10.0, 10.0, 10.0]))
    far = corners + np.array([16.0, 0.0])
    assert tr.check(far, np.ones(2), None) == "fail" and tr.failed_checks == 1
    tr.update(np.array([10.0, 10.0, 40.0, 40.0]), np.array([10.0, 10.0, 10.0, 10.0]))
    assert tr.check(far, np.ones(2), 20.0) == "pass"  # 15 + 0.1 s x 20 px/s = 17 px
    tr.update(np.array([10.0, 10.0, 40.0, 40.0]), np.array([10.0, 10.0, 10.0, 10.0]))
    extra = np.vstack([tr.corners, [[80.0, 40.0]]])
    assert tr.check(extra, np.array([1.0, 1.0, 0.4]), None) == "pass"  # weak extra peak
    tr.update(np.array([10.0, 10.0, 40.0, 40.0]), np.array([10.0, 10.0, 10.0, 10.0]))
    assert tr.check(extra, np.array([1.0, 1.0, 0.6]), None) == "fail"  # strong extra peak
    tr.update(np.array([10.0] * 4), np.array([10.0] * 4))  # the second corner gets none
    assert tr.check(tr.corners, np.ones(2), None) == "fail"
    tr.update(np.array([10.0] * 4), np.array([10.0] * 4))
    assert tr.check(tr.corners, np.ones(2), None) == "fail" and tr.lost


def test_velocity_aware_tracking_takes_in_a_vertex_outside_its_polygon():
    """A strong peak far from every tracked corner fails the paper's check; with velocity-aware
    tracking one outside the tracked polygon joins it (a vertex come into view), while one
    inside it, which no vertex of a convex object can be, still fails the check."""
    square = np.array([[10.0, 10.0], [50.0, 10.0], [50.0, 50.0], [10.0, 50.0]])
    outcomes, trackers = {}, {}
    for aware, extra in ((False, [80.0, 30.0]), (True, [80.0, 30.0]), (True, [30.0, 30.0])):
        cfg = TrackingConfig(min_check_corner_events=1, min_corner_updates=1, velocity_aware=aware)
        tr = trackers[aware, extra[0]] = CornerTracker(cfg)
        tr.start(square, 0)
        tr.update(square[:, 0], square[:, 1])
        peaks = np.vstack([square, [extra]])
        outcomes[aware, extra[0]] = (tr.check(peaks, np.ones(5), None), len(tr.corners))
    assert outcomes == {
        (False, 80.0): ("fail", 4),
        (True, 80.0): ("pass", 5),
        (True, 30.0): ("fail", 4),
    }
    joined = trackers[True, 80.0]
    joined.update(square[:, 0], square[:, 1])  # the new corner fires nothing: held to the next
    assert joined.check(np.vstack([square, [[80.0, 30.0]]]), np.ones(5), None) == "fail"


def test_directed_distance():
    a = np.array([[0.0, 0.0], [10.0, 0.0]])
    assert directed_distance(a, np.array([[0.0, 3.0]])) == pytest.approx(np.hypot(10, 3))
    assert directed_distance(np.empty((0, 2)), a) == 0.0
    assert directed_distance(a, np.empty((0, 2))) == float("inf")


# -- SAVE ---------------------------------------------------------------------------------------
def test_contiguity_counts_steps_within_the_radius():
    c = Contiguity(2.0)
    steps = [(10, 10), (11, 10), (12.5, 10), (12.5, 12.0), (16, 12), (17, 12), None, (17, 12)]
    counts = [c.update(None if p is None else np.array(p, float)) for p in steps]
    assert counts == [0, 1, 2, 3, 0, 1, 0, 0]
    shift = np.array([[1.0, 0.0, 5.0], [0.0, 1.0, 0.0]])
    moving = [c.update(np.array([17.0 + 5 * k, 12.0]), shift) for k in range(1, 4)]
    assert moving == [1, 2, 3]  # 5 px per update, as the flow predicts
    c.update(None)
    assert c.count == 0 and c.previous is None  # lost: what the observation reads


def test_save_keeps_the_last_virtual_events_in_order_in_its_ring():
    s = SaveSurface(W, H, trail_us=30_000, period_us=10_000)  # room for 4
    for k in range(7):
        s.add(k * 10_000, np.array([float(k), 2.0 * k]))
    expected = [[k * 10_000, float(k), 2.0 * k] for k in (4, 5, 6)]  # younger than 30 ms at 60
    np.testing.assert_array_equal(s.events(60_000), expected)
    np.testing.assert_array_equal(s.events(59_999), [[30_000, 3.0, 6.0], *expected])
    s.reset()
    assert s.events(60_000).shape == (0, 3) and s.events(10_000).shape == (0, 3)


def test_save_image_levels_and_trail():
    s = SaveSurface(W, H, trail_us=100_000, period_us=10_000)
    for k in range(20):
        s.add(k * 10_000, np.array([5.0 + k, 40.0]))
    img = s.image(190_000, np.array([32.0, 24.0]), np.array([[50.0, 10.0]]))
    assert img[24, 32] == DESIRED_LEVEL and img[24, 36] == DESIRED_LEVEL
    assert (img[9:12, 49:52] == CORNER_LEVEL).all()
    assert img[40, 24] == CENTROID_LEVEL and 0 < img[40, 15] < CENTROID_LEVEL
    assert img[40, 14] == 0 and len(s.events(190_000)) == 10  # older than the trail
    # The desired point is a 9-pixel cross one pixel thick: 17 pixels, none farther than 4.
    cross = np.argwhere(img == DESIRED_LEVEL)
    assert img.dtype == np.uint8 and len(cross) == 17
    assert set(map(tuple, cross)) == {(24, 28 + k) for k in range(9)} | {
        (20 + k, 32) for k in range(9)
    }
    # A desired point far outside the sensor (close to contact) draws nothing, on any side.
    for far in ([-1e12, 24.0], [32.0, 1e12]):
        assert not (s.image(190_000, np.array(far), np.zeros((0, 2))) == DESIRED_LEVEL).any()
