"""The event camera model, case by case: ON and OFF thresholds told apart, every border of an
asymmetric sensor, each pixel and polarity alone, exact low-pass and noise timings, checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ebvs_gym.camera import DVSConfig, EventSimulator, log_response
from ebvs_gym.testing import assert_events_in_step, frame_for_log

CLEAN = DVSConfig.preset("clean")
# ON and OFF thresholds apart, so that a path that reads the wrong one is told apart.
C_ON, C_OFF = 0.3, 0.15
ASYM = CLEAN.replace(contrast_threshold_on=C_ON, contrast_threshold_off=C_OFF)
W, H = 7, 5  # width != height


def raster(events: np.ndarray, width: int) -> np.ndarray:
    return events["y"].astype(np.int64) * width + events["x"]


def test_on_and_off_crossings_each_use_their_own_threshold() -> None:
    sim = EventSimulator(ASYM, 1, 1, seed=0)
    log0 = np.log(0.2)
    sim.reset(frame_for_log(np.full((1, 1), log0)), 0)
    up = sim.step(frame_for_log(np.full((1, 1), log0 + 2.5 * C_ON)), 1_000)
    # Up by 2.5 C_on: ON at 1/2.5 and 2/2.5 of the step; the reference ends at log0 + 2 C_on.
    assert up["p"].tolist() == [1, 1]
    np.testing.assert_allclose(up["t"], [400, 800], atol=1)
    ref = log0 + 2 * C_ON
    target = ref - 3.5 * C_OFF
    down = sim.step(frame_for_log(np.full((1, 1), target)), 2_000)
    # D runs from +0.5 C_on to -3.5 C_off; OFF at the levels -C_off, -2 C_off, -3 C_off.
    d0, d1 = 0.5 * C_ON, -3.5 * C_OFF
    levels = -C_OFF * np.arange(1, 4)
    assert down["p"].tolist() == [0, 0, 0]
    np.testing.assert_allclose(down["t"], 1_000 + (levels - d0) / (d1 - d0) * 1_000, atol=1)


@pytest.mark.parametrize("direction", [1, -1])
def test_each_pixel_counts_its_own_mismatched_threshold(direction: int) -> None:
    config = ASYM.replace(threshold_mismatch_sigma=0.04)
    sim = EventSimulator(config, W, H, seed=3)
    log0 = np.full((H, W), np.log(0.3))
    change = direction * 0.9  # log units; each pixel fires floor(0.9 / its threshold)
    sim.reset(frame_for_log(log0), 0)
    thresholds = sim.threshold_on if direction > 0 else sim.threshold_off
    assert thresholds.shape == (H, W) and thresholds.dtype == np.float32
    events = sim.step(frame_for_log(log0 + change), 1_000)
    ratio = abs(change) / thresholds.astype(np.float64)
    assert np.min(np.abs(ratio - np.rint(ratio))) > 1e-3  # no pixel at a rounding edge
    counts = np.bincount(raster(events, W), minlength=W * H).reshape(H, W)
    np.testing.assert_array_equal(counts, np.floor(ratio))
    assert np.all(events["p"] == (1 if direction > 0 else 0))


def test_events_land_on_every_border_of_an_asymmetric_sensor() -> None:
    """One pixel per corner (and the centre) changes, each by a different count of C_on."""
    pixels = {(0, 0): 1, (W - 1, 0): 2, (0, H - 1): 3, (W - 1, H - 1): 4, (3, 2): 5}
    log0 = np.full((H, W), np.log(0.15))
    log1 = log0.copy()
    for (x, y), k in pixels.items():
        log1[y, x] += (k + 0.5) * C_ON
    sim = EventSimulator(ASYM, W, H, seed=0)
    sim.reset(frame_for_log(log0), 0)
    events = sim.step(frame_for_log(log1), 1_000)
    fired = {}
    for e in events:
        fired[(int(e["x"]), int(e["y"]))] = fired.get((int(e["x"]), int(e["y"])), 0) + 1
    assert fired == pixels
    assert np.all(events["p"] == 1)
    # A fall on one corner alone: OFF events there only.
    events = sim.step(frame_for_log(log1 - np.where(np.arange(W) == W - 1, 2.5 * C_OFF, 0)), 2_000)
    off = events[events["p"] == 0]
    assert set(zip(off["x"].tolist(), off["y"].tolist(), strict=True)) == {
        (W - 1, y) for y in range(H)
    }


def test_a_fresh_simulator_has_no_hot_pixels_and_zero_counters() -> None:
    sim = EventSimulator(ASYM, W, H, seed=0)
    mask = sim.hot_pixel_mask
    assert mask.shape == (H, W) and not mask.any()
    assert (sim.stats.frames, sim.stats.events, sim.stats.noise_events) == (0, 0, 0)


@pytest.mark.parametrize(
    ("width", "height", "name"),
    [(0, 5, "width"), (5, 0, "height"), (65_536, 1, "width"), (1, 65_536, "height"),
     (2.5, 5, "width"), (5, 2.5, "height"), (-1, 5, "width")],
)  # fmt: skip
def test_bad_sizes_are_rejected_naming_the_size(width, height, name: str) -> None:
    with pytest.raises(ValueError, match=rf"^{name} must be a positive integer below 65536, got"):
        EventSimulator(CLEAN, width, height)


def test_the_largest_sizes_are_accepted_and_a_bad_config_is_named() -> None:
    sim = EventSimulator(CLEAN, 65_535, 1, seed=0)
    sim.reset(np.zeros((1, 65_535), np.float32), 0)
    assert EventSimulator(CLEAN, 1, 65_535).height == 65_535
    with pytest.raises(TypeError, match="config must be a DVSConfig, got dict"):
        EventSimulator({"contrast_threshold_on": 0.2}, 4, 4)


def test_step_and_frame_errors_say_what_is_wrong() -> None:
    sim = EventSimulator(CLEAN, W, H, seed=0)
    frame = np.zeros((H, W), np.float32)
    with pytest.raises(
        ValueError, match=r"^EventSimulator\.step called before reset\(frame, t_us\)$"
    ):
        sim.step(frame, 1_000)
    with pytest.raises(ValueError, match="frame must be a numpy array, got list"):
        sim.reset(frame.tolist(), 0)
    with pytest.raises(ValueError, match=r"\(H, W\) = \(5, 7\), got float32 of shape \(7, 5\)"):
        sim.reset(np.zeros((W, H), np.float32), 0)


def test_log_response_keeps_the_shape_and_widens_non_float32_input() -> None:
    knee, eps = CLEAN.linlog_intensity, CLEAN.log_eps
    grid = np.linspace(0.0, 1.0, 12).reshape(3, 4)  # both sides of the knee, 2-D
    expected = np.where(
        grid >= knee, np.log(grid + eps), np.log(knee + eps) + (grid - knee) / (knee + eps)
    )
    for dtype, tolerance in ((np.float32, 1e-6), (np.float64, 1e-12)):
        out = log_response(grid.astype(dtype), eps, knee)
        assert out.shape == (3, 4) and out.dtype == dtype
        np.testing.assert_allclose(out, expected, rtol=0, atol=tolerance)
    ints = log_response(np.array([[0, 1]]), eps, knee)
    assert ints.dtype == np.float64
    np.testing.assert_allclose(ints, [[expected[0, 0], expected[-1, -1]]], rtol=0, atol=1e-12)


def lowpass_events(cutoff_hz, i0, i1, dt, steps, config=ASYM):
    """The filtered pixel's events, computed here in float64 from the v2e model."""
    eps, knee = config.log_eps, config.linlog_intensity

    def response(i: float) -> float:  # lin-log: the tangent line below the knee
        i = float(np.float32(i))
        return math.log(i + eps) if i >= knee else math.log(knee + eps) + (i - knee) / (knee + eps)

    lp = ref = response(i0)
    target = response(i1)
    i1 = float(np.float32(i1))
    f_c = cutoff_hz * (255.0 * i1 + 20.0) / 275.0
    alpha = 1.0 - math.exp(-2.0 * math.pi * f_c * dt * 1e-6)
    times, polarity = [], []
    for k in range(steps):
        new = lp + alpha * (target - lp)
        while True:
            if new - ref >= C_ON:
                level, p = ref + C_ON, 1
            elif new - ref <= -C_OFF:
                level, p = ref - C_OFF, 0
            else:
                break
            times.append(k * dt + (level - lp) / (new - lp) * dt)
            polarity.append(p)
            ref = level
        gap = min(abs(new - ref - C_ON), abs(new - ref + C_OFF))
        assert gap > 1e-4  # no level within float32 rounding of a frame's value
        lp = new
    return np.array(times), np.array(polarity)


@pytest.mark.parametrize(
    ("cutoff_hz", "i0", "i1", "dt"),
    [
        (100.0, 0.2, 0.9, 500),
        (100.0, 0.9, 0.1, 700),
        (40.0, 0.5, 0.06, 2_000),
        (0.5, 0.2, 0.9, 1_000),
    ],
)
def test_low_pass_events_follow_the_exact_first_order_step(cutoff_hz, i0, i1, dt) -> None:
    """Bright and dark targets (the cut-off's intensity scaling and its floor), and a cut-off
    below 1 Hz that must still filter."""
    steps = 20
    sim = EventSimulator(ASYM.replace(photoreceptor_cutoff_hz=cutoff_hz), 1, 1, seed=0)
    sim.reset(np.full((1, 1), i0, np.float32), 0)
    after = np.full((1, 1), i1, np.float32)
    events = np.concatenate([sim.step(after, dt * (k + 1)) for k in range(steps)])
    times, polarity = lowpass_events(cutoff_hz, i0, i1, dt, steps)
    assert events["p"].tolist() == polarity.tolist()
    np.testing.assert_allclose(events["t"], times, rtol=0, atol=1.0)
    if cutoff_hz < 1.0:
        assert events.size == 0  # 20 ms is a small part of a 2 s time constant
    else:
        assert events.size >= 4


def test_a_long_step_orders_simultaneous_events_by_pixel() -> None:
    """Past the counting sort's span (64 ms) the comparison sort must be stable too: ties in
    raster order."""
    width, height = 9, 4
    log0 = np.full((height, width), np.log(0.1))
    sim = EventSimulator(ASYM, width, height, seed=0)
    sim.reset(frame_for_log(log0), 0)
    span = 200_000
    events = sim.step(frame_for_log(log0 + 2.5 * C_ON), span)  # ON at 2/5 and 4/5 of it
    assert events.size == 2 * width * height
    np.testing.assert_allclose(events["t"], np.repeat([0.4 * span, 0.8 * span], 36), atol=1)
    for t in np.unique(events["t"]):
        np.testing.assert_array_equal(raster(events[events["t"] == t], width), np.arange(36))


def test_shot_noise_reaches_every_pixel_with_both_polarities() -> None:
    rate_hz, seconds = 2_000.0, 1.0
    sim = EventSimulator(CLEAN.replace(shot_noise_rate_hz=rate_hz), 3, 2, seed=8)
    frame = np.full((2, 3), 0.5, np.float32)
    sim.reset(frame, 0)
    events = np.concatenate([sim.step(frame, t) for t in range(100_000, 1_000_001, 100_000)])
    counts = np.bincount(2 * raster(events, 3) + events["p"], minlength=12)
    expected = rate_hz * seconds / 2  # per pixel and polarity
    assert np.all(np.abs(counts - expected) < 5 * np.sqrt(expected)), counts


def test_shot_noise_below_one_hertz_still_fires() -> None:
    rate_hz = 0.5
    sim = EventSimulator(CLEAN.replace(shot_noise_rate_hz=rate_hz), 200, 100, seed=9)
    frame = np.full((100, 200), 0.5, np.float32)
    sim.reset(frame, 0)
    events = np.concatenate([sim.step(frame, t) for t in (250_000, 500_000, 750_000, 1_000_000)])
    expected = rate_hz * 200 * 100
    assert abs(events.size - expected) < 5 * np.sqrt(expected)


def test_hot_pixels_fire_exactly_every_period_from_a_random_phase() -> None:
    rate_hz, t_reset = 2_000.0, 7_000
    period = round(1e6 / rate_hz)
    config = CLEAN.replace(hot_pixel_fraction=0.02, hot_pixel_rate_hz=rate_hz)
    sim = EventSimulator(config, 40, 30, seed=10)
    frame = np.full((30, 40), 0.5, np.float32)
    sim.reset(frame, t_reset)
    mask = sim.hot_pixel_mask
    assert mask.sum() == 24
    events = []
    for t in range(t_reset + 10_000, t_reset + 600_001, 10_000):  # 20 firings a step
        events.append(sim.step(frame, t))
        assert_events_in_step(events[-1], t - 10_000, t)
    events = np.concatenate(events)
    index = raster(events, 40)
    assert set(index.tolist()) == set(np.flatnonzero(mask.ravel()).tolist())
    firsts = []
    for pixel in np.unique(index):
        times = events["t"][index == pixel]
        assert np.all(np.diff(times) == period)  # not a microsecond of drift in 1200 periods
        assert t_reset < times[0] <= t_reset + period
        firsts.append(times[0])
    assert len(set(firsts)) > 12  # the phases are drawn per pixel
    assert sim.stats.noise_events == sim.stats.events == events.size
    assert sim.stats.frames == 61


def test_hot_pixel_rates_at_and_below_one_hertz() -> None:
    frame = np.full((10, 10), 0.5, np.float32)
    off = EventSimulator(CLEAN.replace(hot_pixel_fraction=0.5, hot_pixel_rate_hz=0.0), 10, 10)
    off.reset(frame, 0)
    assert not off.hot_pixel_mask.any() and off.step(frame, 1_000_000).size == 0
    slow = CLEAN.replace(hot_pixel_fraction=0.5, hot_pixel_rate_hz=0.5)
    sim = EventSimulator(slow, 10, 10, seed=11)
    sim.reset(frame, 0)
    assert sim.hot_pixel_mask.sum() == 50  # 50 distinct pixels
    first, second = sim.step(frame, 1_000_000), sim.step(frame, 2_000_000)
    # A 2 s period from a phase in [0, 2 s): each hot pixel fires exactly once in 2 s, in
    # either second alike.
    events = np.concatenate([first, second])
    np.testing.assert_array_equal(
        np.bincount(raster(events, 10), minlength=100), sim.hot_pixel_mask.ravel()
    )
    assert 10 <= second.size <= 40  # binomial(50, 1/2)


def test_leak_phases_are_drawn_per_pixel() -> None:
    """Without jitter a still pixel leaks one ON event per second, at 1 - its phase."""
    sim = EventSimulator(CLEAN.replace(leak_rate_hz=1.0, leak_rate_jitter_fraction=0.0), 60, 40)
    frame = np.full((40, 60), 0.5, np.float32)
    sim.reset(frame, 0, seed=12)
    events = np.concatenate([sim.step(frame, t) for t in range(20_000, 980_001, 20_000)])
    # Pixels whose phase puts their event in the last 20 ms are left out of the window.
    assert np.all(np.bincount(raster(events, 60), minlength=2_400) <= 1)
    per_tenth = np.histogram(events["t"], bins=np.linspace(0, 980_000, 8))[0]
    expected = 2_400 * 0.14
    assert np.all(np.abs(per_tenth - expected) < 5 * np.sqrt(expected)), per_tenth


def test_leak_rate_jitter_spreads_the_rates_around_the_mean() -> None:
    rate_hz, jitter, seconds = 1.0, 0.5, 10
    config = CLEAN.replace(leak_rate_hz=rate_hz, leak_rate_jitter_fraction=jitter)
    sim = EventSimulator(config, 60, 40, seed=13)
    frame = np.full((40, 60), 0.5, np.float32)
    sim.reset(frame, 0)
    events = np.concatenate(
        [sim.step(frame, t) for t in range(200_000, seconds * 1_000_000 + 1, 200_000)]
    )
    counts = np.bincount(raster(events, 60), minlength=2_400)
    # Rates r (1 + j N) clipped at 0: mean E[max(1 + j N, 0)] = Phi(2) + j phi(2) for j = 1/2.
    mean_factor = 0.5 * (1 + math.erf(2 / math.sqrt(2))) + jitter * math.exp(-2) / math.sqrt(
        2 * math.pi
    )
    assert counts.mean() == pytest.approx(rate_hz * seconds * mean_factor, rel=0.05)
    assert 0.7 * jitter * rate_hz * seconds < counts.std() < 1.2 * jitter * rate_hz * seconds


def test_off_events_fire_after_a_late_reset_with_leak() -> None:
    """The leak drift counts from the reset's time, not from zero: counted from zero, the drift
    of 2 s (0.6) would put every pixel back inside its band."""
    config = ASYM.replace(leak_rate_hz=1.0, leak_rate_jitter_fraction=0.0)
    sim = EventSimulator(config, W, H, seed=14)
    log0 = np.full((H, W), np.log(0.5))
    t_reset = 1_000_000
    sim.reset(frame_for_log(log0), t_reset)
    events = sim.step(frame_for_log(log0 - C_ON - 2.5 * C_OFF), t_reset + 1_000)
    # The reference sits within C_on below L: the fall crosses 2 to 4 OFF levels, no ON.
    counts = np.bincount(raster(events, W), minlength=W * H)
    assert np.all(events["p"] == 0)
    assert counts.min() >= 2 and counts.max() <= 4


def test_crossing_bound_covers_every_crossing_of_either_polarity() -> None:
    """The output buffers are sized by this bound: numba does not check their bounds."""
    from ebvs_gym.camera.dvs import _crossing_bound

    # Pixel 0: D = 0.5 - (-0.5) = 1.0, 10 ON crossings of 0.1 (its C_off is 0.3);
    # pixel 1: D = 0.2 - 1.7 + 1e-6 * 500 000 = -1.0, 10 OFF crossings of 0.1 (C_on 0.3).
    lp = np.array([0.5, 0.2], np.float32)
    ref = np.array([-0.5, 1.7], np.float32)
    thr_on = np.array([0.1, 0.3], np.float32)
    thr_off = np.array([0.3, 0.1], np.float32)
    drift = np.array([0.0, 1e-6], np.float32)
    active = np.array([0, 1], np.int64)
    for pixel in (0, 1):
        bound = _crossing_bound(active[pixel : pixel + 1], lp, ref, thr_on, thr_off, drift, 500_000)
        assert bound >= 10
    # Half of the change from the drift: D = 0.5 - 0 + 1e-6 * 500 000 = 1.0, 10 ON crossings.
    bound = _crossing_bound(
        active[:1], lp[:1], np.zeros(1, np.float32), thr_on[:1], thr_off[:1], drift[1:], 500_000
    )
    assert bound >= 10


def test_leak_events_of_a_still_pixel_are_exactly_one_period_apart() -> None:
    """The interpolation counts the drift from the reset's time at both ends of a step."""
    config = CLEAN.replace(leak_rate_hz=2.0, leak_rate_jitter_fraction=0.0)
    sim = EventSimulator(config, 4, 3, seed=15)
    frame = np.full((3, 4), 0.5, np.float32)
    t_reset = 300_000
    sim.reset(frame, t_reset)
    events = np.concatenate(
        [sim.step(frame, t) for t in range(t_reset + 70_000, t_reset + 2_000_001, 70_000)]
    )
    index = raster(events, 4)
    assert np.all(events["p"] == 1)
    for pixel in range(12):
        times = events["t"][index == pixel]
        assert times.size >= 3 and t_reset < times[0] <= t_reset + 500_000
        np.testing.assert_allclose(np.diff(times), 500_000, rtol=0, atol=3)


def test_noise_at_the_end_of_the_refractory_period_fires() -> None:
    """Hot pixels at a 1 ms period: a 1 ms refractory period keeps every event (it ends
    exactly on the next one), 1.5 ms keeps every other one (later ones in a frame too)."""
    frame = np.full((2, 3), 0.5, np.float32)
    for refractory, spacing in ((1_000, 1_000), (1_500, 2_000)):
        config = CLEAN.replace(
            hot_pixel_fraction=1.0, hot_pixel_rate_hz=1_000.0, refractory_us=refractory
        )
        sim = EventSimulator(config, 3, 2, seed=16)
        sim.reset(frame, 0)
        events = np.concatenate([sim.step(frame, t) for t in range(10_000, 100_001, 10_000)])
        index = raster(events, 3)
        for pixel in range(6):
            times = events["t"][index == pixel]
            assert np.all(np.diff(times) == spacing)
            assert times.size >= 100_000 // spacing - 1


def test_a_crossing_in_a_steps_first_half_microsecond_is_stamped_inside_the_step() -> None:
    sim = EventSimulator(ASYM, 1, 1, seed=0)
    log0 = np.log(0.2)
    sim.reset(frame_for_log(np.full((1, 1), log0)), 0)
    # Just below the first level, then up by one threshold over 1 ms: the first crossing is
    # 0.2 µs into the step (rounds to the step's start), the second 1 ms later.
    assert sim.step(frame_for_log(np.full((1, 1), log0 + 0.9998 * C_ON)), 1_000).size == 0
    events = sim.step(frame_for_log(np.full((1, 1), log0 + 1.9998 * C_ON)), 2_000)
    assert events["t"].tolist() == [1_001] and events["p"].tolist() == [1]


def test_a_crossing_delayed_to_exactly_the_frame_time_fires_in_that_frame() -> None:
    sim = EventSimulator(ASYM.replace(refractory_us=600), 1, 1, seed=0)
    log0 = np.log(0.2)
    sim.reset(frame_for_log(np.full((1, 1), log0)), 0)
    # Crossings at 400 and 800 µs; the second is delayed to 400 + 600 = 1000, the frame's time.
    events = sim.step(frame_for_log(np.full((1, 1), log0 + 2.5 * C_ON)), 1_000)
    assert events["t"].tolist() == [400, 1_000]


@pytest.mark.parametrize("end", [2.1, 2.4])
@pytest.mark.parametrize(("sign", "threshold"), [(1, C_ON), (-1, C_OFF)])
def test_a_pending_crossing_fires_when_the_refractory_period_ends_as_the_signal_turns(
    end, sign, threshold
):
    """A crossing held back by the refractory period is due when the period ends, also when D
    moves back toward its level in the next frame (but is still past it at the frame)."""
    sim = EventSimulator(ASYM.replace(refractory_us=800), 1, 1, seed=0)
    log0 = np.log(0.4)
    sim.reset(frame_for_log(np.full((1, 1), log0)), 0)
    # 2.5 thresholds: crossings at 400 and 800 µs; the second is held to 400 + 800 = 1200.
    first = sim.step(frame_for_log(np.full((1, 1), log0 + sign * 2.5 * threshold)), 1_000)
    assert first["t"].tolist() == [400]
    # Back to `end` thresholds: D is past the second level all through (1000, 2000].
    second = sim.step(frame_for_log(np.full((1, 1), log0 + sign * end * threshold)), 2_000)
    assert second["t"].tolist() == [1_200] and second["p"].tolist() == [int(sign > 0)]


def test_shot_noise_across_its_drawn_ahead_blocks_stays_in_each_step() -> None:
    """About one arrival a microsecond (10 x 10 pixels at 10 kHz) over 12,000 steps of 1 us:
    three blocks of 4,096 arrivals drawn ahead, each picked up where the last one ended. Every
    event lies in its own step (t_prev, t_cur], and their count is the Poisson mean's."""
    sim = EventSimulator(CLEAN.replace(shot_noise_rate_hz=10_000.0), 10, 10, seed=0)
    frame = np.full((10, 10), 0.5, np.float32)
    sim.reset(frame, 0)
    times, steps = [], []
    for t in range(1, 12_001):
        events = sim.step(frame, t)
        times.append(events["t"])
        steps.append(np.full(events.size, t))
    times, steps = np.concatenate(times), np.concatenate(steps)
    assert np.all(times == steps)  # a 1-us step (t - 1, t] holds the microsecond t alone
    assert abs(times.size - 12_000) < 4 * math.sqrt(12_000)
