"""luvHarris alone: the score map's refreshes, its look-up at all four borders, its state across
calls; expected values from a transcription of the TOS update and OpenCV's cornerHarris."""

import itertools

import cv2
import numpy as np
import pytest

from ebvs_gym.config import ConfigError
from ebvs_gym.events import EVENT_DTYPE
from ebvs_gym.perception import LuvHarrisConfig
from ebvs_gym.perception.luvharris import LuvHarrisDetector

W, H = 64, 48  # not square: a swapped width and height shows


def events(t, x, y):
    out = np.zeros(len(t), dtype=EVENT_DTYPE)
    out["t"], out["x"], out["y"] = t, x, y
    return out


def detector(cfg):
    """A luvHarris detector of the W x H sensor, its surface checked before any event (a wrong
    buffer would be written out of bounds by the compiled kernel: a crash, not a failure)."""
    det = LuvHarrisDetector(cfg, W, H)
    assert det.tos.shape == det.score.shape == (H, W)
    return det


def tos_update(tos, x, y, size, depth):
    """luvHarris's TOS update for one event at (x, y), in place (a direct transcription)."""
    half, floor = size // 2, 255 - size * depth
    centre = tos[y, x] if tos[y, x] >= floor else 0
    win = tos[max(y - half, 0) : y + half + 1, max(x - half, 0) : x + half + 1]
    win[win < floor] = 0
    win[win > centre] -= 1
    tos[y, x] = 255


def harris(tos, block, aperture, k=0.04):
    return cv2.cornerHarris(tos.astype(np.uint8), block, aperture, k)


def burst(rng, t0, centre, n=40, spread=3):
    """n events within ``spread`` px of ``centre`` (clipped to the frame), from time t0 on."""
    x = np.clip(centre[0] + rng.integers(-spread, spread + 1, n), 0, W - 1)
    y = np.clip(centre[1] + rng.integers(-spread, spread + 1, n), 0, H - 1)
    return events(t0 + np.arange(n), x, y)


def test_a_new_detector_holds_an_empty_surface_and_map_of_the_sensor_size():
    for size in (3, 9, 15):
        det = detector(LuvHarrisConfig(tos_kernel_size=size))
        assert not det.tos.any() and not det.score.any() and det.n_refreshes == 0


# Clusters in the middle, at each border and at each corner of the frame.
PLACES = [(32, 24), (1, 20), (30, 1), (62, 25), (30, 46), (0, 0), (63, 0), (0, 47), (63, 47)]


@pytest.mark.parametrize(
    ("size", "block", "aperture", "k", "support"),
    [(5, 5, 5, 0.04, 4), (9, 4, 7, 0.1, 5), (15, 7, 3, 0.0, 4)],
)
def test_each_refresh_leaves_the_score_map_of_the_whole_tos(size, block, aperture, k, support):
    """A refresh recomputes only around what changed, yet the map equals cornerHarris of the
    whole TOS everywhere, changes in the middle, at each border and at each corner; TOS windows
    up to 8 and beyond 8 wide (the kernel's two row widths)."""
    cfg = LuvHarrisConfig(
        tos_kernel_size=size,
        block_size=block,
        aperture_size=aperture,
        harris_k=k,
        refresh_period_us=1_000,
    )
    det = detector(cfg)
    assert det.support == support  # block // 2 + aperture // 2, by hand
    rng = np.random.default_rng(7)
    ref = np.zeros((H, W), np.int64)
    # First a field of events all over the frame, so that later windows clear pixels to their
    # edges; then a cluster in each place, a period each.
    field = events(np.arange(2_000) // 2, rng.integers(0, W, 2_000), rng.integers(0, H, 2_000))
    for period, place in enumerate([None, *PLACES]):
        before = ref.copy()  # the TOS at this period's first event, when the map refreshes
        ev = field if place is None else burst(rng, period * 1_000, place)
        det.detect(ev)
        for e in ev:
            tos_update(ref, int(e["x"]), int(e["y"]), size, cfg.tos_depth)
        np.testing.assert_array_equal(det.tos, ref)
        expected = harris(before, block, aperture, k)
        np.testing.assert_allclose(det.score, expected, rtol=0, atol=1e-6 * np.abs(expected).max())
    assert det.n_refreshes == len(PLACES)


def test_refresh_all_scores_a_loaded_tos_to_its_edges():
    det = detector(LuvHarrisConfig())
    rng = np.random.default_rng(2)
    loaded = (rng.random((H // 4, W // 4)) < 0.5).repeat(4, 0).repeat(4, 1) * 255
    loaded = np.roll(loaded, (-2, -2), axis=(0, 1)).astype(np.uint8)  # block corners at row 1
    det.tos[:] = loaded
    det.refresh_all()
    expected = harris(loaded, 5, 5)
    assert np.abs(expected[:, 0]).max() > 1e-3 and np.abs(expected[0]).max() > 1e-3
    np.testing.assert_allclose(det.score, expected, rtol=0, atol=1e-6 * np.abs(expected).max())
    assert det.n_refreshes == 1


@pytest.mark.parametrize(("block", "aperture", "support"), [(5, 5, 4), (4, 7, 5), (7, 3, 4)])
def test_an_event_is_a_corner_where_the_map_exceeds_the_threshold_away_from_every_border(
    block, aperture, support
):
    """Events on the last rows and columns inside and outside the support of each border, and at
    the frame's four corners, looked up in a given map (no refresh: one period)."""
    cfg = LuvHarrisConfig(block_size=block, aperture_size=aperture, threshold=0.5)
    det = detector(cfg)
    det.score[:] = 1.0
    det.score[20, 30] = 0.5  # at the threshold: not above it
    det.score[21, 30] = 0.51
    m = support
    xs = [0, m - 1, m, 30, W - m - 1, W - m, W - 1]
    ys = [0, m - 1, m, 24, H - m - 1, H - m, H - 1]
    grid = [(x, y) for x in xs for y in ys] + [(30, 20), (30, 21)]
    x, y = np.array(grid).T
    is_corner, positions = det.detect(events(np.arange(len(grid)), x, y))
    inside = (m <= x) & (x < W - m) & (m <= y) & (y < H - m)
    expected = inside & ~((x == 30) & (y == 20))
    assert expected.sum() == 3 * 3 + 1  # x and y each in {m, 30, W - m - 1} (H - m - 1), + 0.51
    np.testing.assert_array_equal(is_corner, expected)
    np.testing.assert_array_equal(positions, np.stack([x, y], 1)[expected])
    assert positions.dtype == np.float64


def reference_corners(ev, cfg, support):
    """is_corner of luvHarris from the transcription: a refresh at the first event at or after
    each multiple of the period (counted from the first event), the look-up away from borders."""
    ref = np.zeros((H, W), np.int64)
    score = np.zeros((H, W), np.float32)
    period = cfg.refresh_period_us
    next_us = (int(ev["t"][0]) // period + 1) * period
    out, refreshes = np.zeros(ev.size, bool), 0
    for i, e in enumerate(ev):
        t, x, y = int(e["t"]), int(e["x"]), int(e["y"])
        if t >= next_us:
            score = harris(ref, cfg.block_size, cfg.aperture_size, cfg.harris_k)
            while next_us <= t:
                next_us += period
            refreshes += 1
        tos_update(ref, x, y, cfg.tos_kernel_size, cfg.tos_depth)
        m = support
        out[i] = m <= x < W - m and m <= y < H - m and score[y, x] > cfg.threshold
    return out, refreshes


def test_results_do_not_depend_on_how_the_stream_is_chunked():
    """The refresh schedule and the surface carry over between calls: chunks that split a
    period, end on a refresh time, hold one event or none give the reference's corners."""
    cfg = LuvHarrisConfig(tos_kernel_size=5, threshold=0.2, refresh_period_us=1_000)
    rng = np.random.default_rng(5)
    n = 1200
    t = np.sort(rng.integers(300, 9_000, n))
    t[600:] += 5_000  # an empty stretch of several periods
    ev = events(t, rng.integers(0, 30, n), rng.integers(0, 22, n))
    expected, refreshes = reference_corners(ev, cfg, support=4)
    assert 0.05 < expected.mean() < 0.95
    at_refresh = int(np.searchsorted(t, 4_000))  # a chunk starts on a refresh time
    cuts = [0, 1, 1, 2, 250, at_refresh, at_refresh + 1, 700, n]
    for bounds in (cuts, [0, n]):
        det = detector(cfg)
        got = np.concatenate([det.detect(ev[a:b])[0] for a, b in itertools.pairwise(bounds)])
        np.testing.assert_array_equal(got, expected)
        assert det.n_refreshes == refreshes


@pytest.mark.parametrize(
    ("times", "refreshes"),
    [((999, 1000), 1), ((1000, 1999), 0), ((1000, 2000), 1), ((0, 999, 5000), 1)],
)
def test_the_first_refresh_is_at_the_first_period_multiple_after_the_first_event(times, refreshes):
    det = detector(LuvHarrisConfig(refresh_period_us=1_000))
    det.detect(events(times, [20] * len(times), [20] * len(times)))
    assert det.n_refreshes == refreshes


def test_every_event_updates_the_surface_even_alone():
    det = detector(LuvHarrisConfig())
    is_corner, positions = det.detect(events([], [], []))
    assert is_corner.shape == (0,) and positions.shape == (0, 2)
    det.detect(events([5], [3], [40]))
    assert det.tos[40, 3] == 255 and np.count_nonzero(det.tos) == 1
    det.reset()
    det.detect(events([5, 6], [10, 50], [10, 30]))  # far apart: neither touches the other
    assert det.tos[10, 10] == det.tos[30, 50] == 255 and np.count_nonzero(det.tos) == 2


def test_reset_forgets_the_surface_the_map_and_the_schedule():
    det = detector(LuvHarrisConfig(refresh_period_us=1_000))
    det.detect(events([100, 1_500, 2_500], [20, 21, 22], [20, 20, 20]))
    assert det.n_refreshes == 2 and det.score.any()
    det.reset()
    assert not det.tos.any() and not det.score.any() and det.n_refreshes == 0
    det.detect(events([7_100, 7_900], [20, 21], [20, 20]))  # the schedule restarts at 8 ms
    assert det.n_refreshes == 0
    det.detect(events([8_000], [22], [20]))
    assert det.n_refreshes == 1


def test_bad_settings_are_refused_with_clear_errors():
    with pytest.raises(ConfigError, match="tos_kernel_size=6 must be odd"):
        LuvHarrisConfig(tos_kernel_size=6)
    with pytest.raises(ConfigError, match="tos_depth=17 is outside"):
        LuvHarrisConfig(tos_kernel_size=15, tos_depth=17)
    LuvHarrisConfig(tos_kernel_size=15, tos_depth=16)  # the largest window and depth: 240 < 255
