"""The event camera model: exact crossings, refractory period, noise statistics, errors."""

from __future__ import annotations

import numpy as np
import pytest

from ebvs_gym.camera import DVSConfig, EventSimulator, log_response
from ebvs_gym.config import ConfigError
from ebvs_gym.testing import assert_events_in_step, frame_for_log

W, H = 240, 180
CLEAN = DVSConfig.preset("clean")
C = CLEAN.contrast_threshold_on


def per_pixel(events: np.ndarray, width: int) -> dict[int, np.ndarray]:
    """Events grouped by raster index (each group in time order)."""
    index = events["y"].astype(np.int64) * width + events["x"]
    order = np.lexsort((events["t"], index))
    groups = np.split(events[order], np.flatnonzero(np.diff(index[order])) + 1)
    return {int(g["y"][0]) * width + int(g["x"][0]): g for g in groups if g.size}


@pytest.mark.parametrize("direction", [1, -1])
def test_clean_model_fires_k_events_at_the_interpolated_crossing_times(direction: int) -> None:
    rng = np.random.default_rng(1)
    k = rng.integers(0, 6, (H, W))
    fraction = rng.uniform(0.05, 0.95, (H, W))  # plus less than one threshold
    change = direction * (k + fraction) * C
    log0 = np.full((H, W), np.log(0.25)) - np.minimum(change, 0)  # keeps every frame in range
    sim = EventSimulator(CLEAN, W, H, seed=0)
    t0, t1 = 5_000, 6_000
    sim.reset(frame_for_log(log0), t_us=t0)
    events = sim.step(frame_for_log(log0 + change), t_us=t1)

    assert_events_in_step(events, t0, t1)
    assert events.size == k.sum()
    assert np.all(events["p"] == (1 if direction > 0 else 0))
    # The j-th event of a pixel whose log rises by |change| crosses at j C / |change|.
    index = events["y"].astype(np.int64) * W + events["x"]
    order = np.lexsort((events["t"], index))
    index, times = index[order], events["t"][order]
    np.testing.assert_array_equal(np.bincount(index, minlength=W * H), k.ravel())
    first = np.searchsorted(index, index)  # where each event's pixel starts
    j = np.arange(index.size) - first + 1
    expected = t0 + j * C / np.abs(change.ravel()[index]) * (t1 - t0)
    np.testing.assert_allclose(times, expected, rtol=0, atol=1.0)


def test_constant_frames_fire_nothing_when_clean() -> None:
    frame = np.random.default_rng(2).uniform(0.0, 1.0, (H, W)).astype(np.float32)
    sim = EventSimulator(CLEAN, W, H, seed=0)
    sim.reset(frame, 0)
    for t in range(1_000, 20_001, 1_000):
        assert sim.step(frame, t).size == 0


def test_a_fall_after_a_rise_counts_from_the_moved_reference() -> None:
    sim = EventSimulator(CLEAN, 1, 1, seed=0)
    log0 = np.log(0.2)
    sim.reset(frame_for_log(np.full((1, 1), log0)), 0)
    up = sim.step(frame_for_log(np.full((1, 1), log0 + 3.5 * C)), 1_000)
    down = sim.step(frame_for_log(np.full((1, 1), log0 - 0.5 * C)), 2_000)
    assert up["p"].tolist() == [1, 1, 1]
    # The reference stands at log0 + 3C: the fall of 4C crosses log0 + 2C, + C and + 0.
    assert down["p"].tolist() == [0, 0, 0]
    np.testing.assert_allclose(down["t"], 1_000 + np.array([1.5, 2.5, 3.5]) / 4 * 1_000, atol=1)


def test_refractory_period_spaces_events_and_delays_rather_than_drops_them() -> None:
    config = CLEAN.replace(refractory_us=500)
    sim = EventSimulator(config, 1, 1, seed=0)
    log0 = np.log(0.1)
    sim.reset(frame_for_log(np.full((1, 1), log0)), 0)
    bright = frame_for_log(np.full((1, 1), log0 + 5.5 * C))
    events = [sim.step(bright, 1_000)]  # five crossings within 1 ms
    events += [sim.step(bright, t) for t in range(2_000, 6_001, 1_000)]
    events = np.concatenate(events)
    assert events.size == 5  # none lost
    assert np.all(np.diff(events["t"]) >= 500)
    # The first crossing at 1/5.5 ms, then one per refractory period.
    np.testing.assert_allclose(events["t"], 1_000 / 5.5 + 500 * np.arange(5), atol=1)


def test_no_pixel_fires_twice_within_the_refractory_period_with_noise() -> None:
    config = DVSConfig.preset("noisy").replace(refractory_us=2_000, shot_noise_rate_hz=200.0)
    sim = EventSimulator(config, 64, 48, seed=3)
    rng = np.random.default_rng(3)
    frame = rng.uniform(0.2, 1.0, (48, 64)).astype(np.float32)
    sim.reset(frame, 0)
    events = []
    for t in range(500, 50_001, 500):
        frame = np.clip(frame * rng.uniform(0.8, 1.25, frame.shape), 0, 1).astype(np.float32)
        events.append(sim.step(frame, t))
    events = np.concatenate(events)
    assert events.size > 10_000
    gaps = [np.diff(g["t"]) for g in per_pixel(events, 64).values() if g.size > 1]
    assert np.concatenate(gaps).min() >= 2_000


@pytest.mark.parametrize(
    ("width", "height", "step_us", "seconds"),
    [(W, H, 100_000, 1.0), (20, 20, 1_000, 2.0)],  # many noise events per step, and a few
)
def test_shot_noise_count_and_polarity_match_poisson(
    width: int, height: int, step_us: int, seconds: float
) -> None:
    rate_hz = 5.0
    sim = EventSimulator(CLEAN.replace(shot_noise_rate_hz=rate_hz), width, height, seed=4)
    frame = np.full((height, width), 0.5, np.float32)
    sim.reset(frame, 0)
    steps = range(step_us, round(seconds * 1e6) + 1, step_us)
    events = []
    for t in steps:
        events.append(sim.step(frame, t))
        assert_events_in_step(events[-1], t - step_us, t)
    events = np.concatenate(events)
    expected = rate_hz * width * height * seconds
    assert abs(events.size - expected) < 4 * np.sqrt(expected)
    assert abs(events["p"].sum() - events.size / 2) < 4 * np.sqrt(events.size / 4)
    assert sim.stats.noise_events == events.size == sim.stats.events
    # Spread over the pixels as a Poisson process: per-pixel variance equals the mean.
    counts = np.bincount(
        events["y"].astype(np.int64) * width + events["x"], minlength=width * height
    )
    assert abs(counts.var() / counts.mean() - 1.0) < 5 * np.sqrt(2 / (width * height))


def test_leak_fires_on_events_at_the_leak_rate() -> None:
    rate_hz, seconds = 1.0, 10
    sim = EventSimulator(CLEAN.replace(leak_rate_hz=rate_hz), 60, 40, seed=5)
    frame = np.full((40, 60), 0.5, np.float32)
    sim.reset(frame, 0)
    events = []
    for t in range(100_000, seconds * 1_000_000 + 1, 100_000):
        events.append(sim.step(frame, t))
        assert_events_in_step(events[-1], t - 100_000, t)
    events = np.concatenate(events)
    assert np.all(events["p"] == 1)
    assert events.size == pytest.approx(rate_hz * seconds * 60 * 40, rel=0.02)
    assert sim.stats.noise_events == 0  # leak events are crossings of the drifting reference


def test_hot_pixels_fire_on_events_at_their_constant_rate() -> None:
    config = CLEAN.replace(hot_pixel_fraction=0.001, hot_pixel_rate_hz=1_000.0)
    sim = EventSimulator(config, W, H, seed=6)
    frame = np.full((H, W), 0.5, np.float32)
    sim.reset(frame, 0)
    mask = sim.hot_pixel_mask
    assert mask.sum() == round(0.001 * W * H)
    events = np.concatenate([sim.step(frame, t) for t in range(3_333, 100_000, 3_333)])
    duration_s = 99_990e-6
    assert np.all(mask[events["y"], events["x"]]) and np.all(events["p"] == 1)
    counts = np.bincount(events["y"].astype(np.int64) * W + events["x"], minlength=W * H)
    assert np.all(np.abs(counts[mask.ravel()] - 1_000.0 * duration_s) <= 1)


def test_threshold_mismatch_has_the_configured_spread() -> None:
    sim = EventSimulator(DVSConfig.preset("default"), W, H, seed=7)
    sim.reset(np.full((H, W), 0.5, np.float32), 0)
    for thresholds in (sim.threshold_on, sim.threshold_off):
        assert thresholds.shape == (H, W)
        assert thresholds.std() == pytest.approx(0.03, rel=0.03)
        assert thresholds.mean() == pytest.approx(0.2, abs=0.001)
    assert not np.array_equal(sim.threshold_on, sim.threshold_off)
    with pytest.raises(ValueError):
        sim.threshold_on[0, 0] = 1.0  # read-only


def moving_frames(n: int, seed: int = 0) -> list[np.ndarray]:
    """A blurred bar sweeping right over a gradient, plus a little texture."""
    rng = np.random.default_rng(seed)
    x = np.arange(W, dtype=np.float32)[None, :]
    y = np.arange(H, dtype=np.float32)[:, None]
    texture = rng.uniform(0.9, 1.0, (H, W)).astype(np.float32)
    frames = []
    for i in range(n):
        bar = 1.0 / (1.0 + np.exp(-(x - 40 - 3 * i) / 1.5)) * (y > 30)
        frames.append((0.2 + 0.7 * bar * texture).astype(np.float32))
    return frames


def run(config: DVSConfig, seed: int | None, frames: list[np.ndarray]) -> np.ndarray:
    sim = EventSimulator(config, W, H, seed=seed)
    sim.reset(frames[0], 0)
    return np.concatenate([sim.step(f, 1_000 * (i + 1)) for i, f in enumerate(frames[1:])])


def test_same_seed_same_events_and_different_seeds_differ() -> None:
    frames = moving_frames(12)
    noisy = DVSConfig.preset("noisy")
    first, second = run(noisy, 11, frames), run(noisy, 11, frames)
    assert first.size > 1_000
    np.testing.assert_array_equal(first, second)
    assert not np.array_equal(first, run(noisy, 12, frames))


def test_reset_with_a_seed_restarts_the_stream() -> None:
    frames = moving_frames(5)
    sim = EventSimulator(DVSConfig.preset("noisy"), W, H, seed=None)
    streams = []
    for _ in range(2):
        sim.reset(frames[0], 0, seed=21)
        steps = [sim.step(f, 1_000 * i) for i, f in enumerate(frames[1:], start=1)]
        streams.append(np.concatenate(steps))
    np.testing.assert_array_equal(*streams)


def test_step_does_not_modify_the_frame_and_counts_frames() -> None:
    frames = moving_frames(3)
    copies = [f.copy() for f in frames]
    sim = EventSimulator(DVSConfig.preset("default"), W, H, seed=0)
    sim.reset(frames[0], 0)
    sim.step(frames[1], 1_000)
    sim.step(frames[2], 2_000)
    for frame, copy in zip(frames, copies, strict=True):
        np.testing.assert_array_equal(frame, copy)
    assert sim.stats.frames == 3


def test_photoreceptor_low_pass_delays_dim_pixels_more_than_bright_ones() -> None:
    # Pixel 0 steps 0.5 -> 1.0 (bright), pixel 1 steps 0.02 -> 0.04 (dim, lin-log region).
    def first_and_last_times(config: DVSConfig) -> tuple[np.ndarray, np.ndarray]:
        sim = EventSimulator(config, 2, 1, seed=0)
        sim.reset(np.array([[0.5, 0.02]], np.float32), 0)
        after = np.array([[1.0, 0.04]], np.float32)
        events = np.concatenate([sim.step(after, t) for t in range(100, 30_001, 100)])
        bright, dim = events[events["x"] == 0], events[events["x"] == 1]
        assert bright.size == 3 and dim.size == 1
        return bright["t"], dim["t"]

    bright, dim = first_and_last_times(CLEAN.replace(photoreceptor_cutoff_hz=300.0))
    assert bright[-1] < 2_000 < dim[0]  # bright: tau 0.5 ms; dim: tau about 5 ms
    bright, dim = first_and_last_times(CLEAN)
    assert bright[-1] <= 100 and dim[0] <= 100  # no filter: all at the step


def test_linlog_response_is_continuous_and_smooth_at_the_knee() -> None:
    knee, eps = CLEAN.linlog_intensity, CLEAN.log_eps
    delta = 1e-6
    below, at, above = log_response(np.array([knee - delta, knee, knee + delta]), eps, knee)
    assert at == pytest.approx(np.log(knee + eps))
    assert (at - below) / delta == pytest.approx(1.0 / (knee + eps), rel=1e-3)
    assert (above - at) / delta == pytest.approx(1.0 / (knee + eps), rel=1e-3)
    assert log_response(np.array([0.0]), eps, 0.0)[0] == pytest.approx(np.log(eps))


def test_linlog_keeps_quantised_dark_pixels_quiet() -> None:
    one, two = np.float32(1 / 255), np.float32(2 / 255)
    frames = [np.array([[one if i % 2 else two]], np.float32) for i in range(20)]
    for config, quiet in ((CLEAN, True), (CLEAN.replace(linlog_intensity=0.0), False)):
        sim = EventSimulator(config, 1, 1, seed=0)
        sim.reset(frames[0], 0)
        n = sum(sim.step(f, 1_000 * (i + 1)).size for i, f in enumerate(frames[1:]))
        assert (n == 0) == quiet


@pytest.mark.parametrize(
    ("frame", "message"),
    [
        (np.full((H, W), np.nan, np.float32), "NaN"),
        (np.zeros((H, W + 1), np.float32), "shape"),
        (np.zeros((H, W), np.float64), "float32"),
        (np.full((H, W), 1.5, np.float32), r"\[0, 1\]"),
        ([[0.0] * W] * H, "numpy array"),
    ],
)
def test_bad_frames_are_rejected(frame: np.ndarray, message: str) -> None:
    sim = EventSimulator(CLEAN, W, H, seed=0)
    with pytest.raises(ValueError, match=message):
        sim.reset(frame, 0)
    sim.reset(np.zeros((H, W), np.float32), 0)
    with pytest.raises(ValueError, match=message):
        sim.step(frame, 1_000)


def test_bad_times_and_order_are_rejected() -> None:
    frame = np.zeros((H, W), np.float32)
    sim = EventSimulator(CLEAN, W, H, seed=0)
    with pytest.raises(ValueError, match="before reset"):
        sim.step(frame, 1_000)
    sim.reset(frame, 1_000)
    for t in (1_000, 999):
        with pytest.raises(ValueError, match="after the previous"):
            sim.step(frame, t)
    with pytest.raises(TypeError, match="integer"):
        sim.step(frame, 1_500.0)
    assert sim.step(frame, 1_001).size == 0  # a rejected call changes nothing


def test_config_errors_name_the_key_and_presets() -> None:
    with pytest.raises(ConfigError, match="contrast_threshold"):
        DVSConfig.from_dict({"contrast_threshold": 0.2})
    with pytest.raises(ConfigError, match="refractory_us"):
        DVSConfig(refractory_us=-1)
    with pytest.raises(ValueError, match="clean, default, noisy"):
        DVSConfig.preset("quiet")
    assert DVSConfig.preset("default") == DVSConfig()
    clean = DVSConfig.preset("clean")
    assert clean.shot_noise_rate_hz == clean.leak_rate_hz == clean.refractory_us == 0
    assert clean.photoreceptor_cutoff_hz == clean.threshold_mismatch_sigma == 0
    noisy = DVSConfig.preset("noisy")
    assert (noisy.threshold_mismatch_sigma, noisy.photoreceptor_cutoff_hz) == (0.05, 30.0)
    assert (noisy.leak_rate_hz, noisy.shot_noise_rate_hz) == (0.1, 5.0)
