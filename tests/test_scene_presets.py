"""The harder scenes of issue 26: a textured table (``textured``) and a flickering light
(``flicker``): their images, models, configs, frame rates and events."""

import math

import numpy as np
import pytest

from ebvs_gym.camera import flicker_frame_substeps
from ebvs_gym.config import ConfigError
from ebvs_gym.envs.config import load_env_config
from ebvs_gym.envs.sensor import light_gain
from ebvs_gym.sim.config import RenderConfig, SceneConfig, TableConfig, TextureConfig
from ebvs_gym.sim.model import build_model
from ebvs_gym.sim.textures import michelson_contrast, texture_image

STILL = np.array([0.0, 0.0, 0.0, 0.0, -1.0], np.float32)  # no motion, no suction


def _events_of_step(env, action: np.ndarray) -> int:
    """The events of one env step."""
    return env.step(action)[4]["n_events"]


def _textured(**fields) -> SceneConfig:
    return SceneConfig(table=TableConfig(texture=TextureConfig(**fields)))


# --- texture images ---------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["noise", "wood"])
def test_texture_is_seeded(kind: str) -> None:
    config = TextureConfig(kind=kind, texels=128, scale_m=0.02)
    image = texture_image(config)
    assert image.shape == (128, 128, 3) and image.dtype == np.uint8
    assert np.array_equal(image[..., 0], image[..., 2])  # grey
    assert np.array_equal(image, texture_image(config))
    assert not np.array_equal(image, texture_image(config.replace(seed=1)))


@pytest.mark.parametrize(("kind", "contrast"), [("noise", 0.3), ("wood", 0.12), ("noise", 0.9)])
def test_texture_contrast_is_the_configured_one(kind: str, contrast: float) -> None:
    image = texture_image(TextureConfig(kind=kind, contrast=contrast, texels=128, scale_m=0.02))
    darkest = round(255 * (1 - contrast) / (1 + contrast))  # the 8-bit rounding of the minimum
    assert (image.max(), image.min()) == (255, darkest)
    assert michelson_contrast(image) == pytest.approx(contrast, abs=0.5 / darkest)


def test_noise_levels_are_spread_evenly() -> None:
    # Equalised: a quarter of the texels under p = -1/2, a quarter over +1/2 (a smoothed
    # Gaussian field would keep half of them within about 0.15 of its middle).
    c = 0.4
    grey = texture_image(TextureConfig(kind="noise", contrast=c, texels=128, scale_m=0.02))
    quartiles = np.percentile(grey[..., 0], [25, 50, 75])
    expected = [255 * (1 + c * p) / (1 + c) for p in (-0.5, 0.0, 0.5)]
    assert np.abs(quartiles - expected).max() <= 1.0


@pytest.mark.parametrize("kind", ["noise", "wood"])
def test_texture_tiles_without_a_seam(kind: str) -> None:
    grey = texture_image(TextureConfig(kind=kind, texels=128, scale_m=0.02))[..., 0].astype(int)
    for axis in (0, 1):
        inner = np.abs(np.diff(grey, axis=axis)).max()
        seam = np.abs(np.take(grey, 0, axis=axis) - np.take(grey, -1, axis=axis)).max()
        assert 0 < seam <= inner


def test_texture_feature_scale() -> None:
    # The noise's smoothing sets how fast neighbouring texels differ: 4x the scale, ~1/4 the step.
    def step(scale_m: float) -> float:
        grey = texture_image(TextureConfig(kind="noise", texels=256, scale_m=scale_m))
        return float(np.abs(np.diff(grey[..., 0].astype(float), axis=1)).mean())

    assert 2.5 < step(0.005) / step(0.02) < 6.0


def test_texture_config_errors() -> None:
    with pytest.raises(ValueError, match="no texture image for kind 'none'"):
        texture_image(TextureConfig())
    with pytest.raises(ConfigError, match=r"scale_m=0\.1 must be at most half of tile_m=0\.15"):
        TextureConfig(kind="wood", scale_m=0.1, tile_m=0.15)
    with pytest.raises(ConfigError, match="kind"):
        TextureConfig(kind="marble")


# --- the model --------------------------------------------------------------------------


def test_no_texture_leaves_the_model_as_it_was() -> None:
    plain = build_model(SceneConfig())
    # kind "none": the other texture fields change nothing, and the model has no texture
    other = build_model(_textured(contrast=0.5, scale_m=0.01, seed=3, texels=64))
    assert plain.model.ntex == 0 and (plain.model.mat_texid == -1).all()
    assert plain.spec.to_xml() == other.spec.to_xml()


def test_textured_model_puts_the_texture_on_table_and_floor() -> None:
    config = _textured(kind="wood", tile_m=0.25, texels=64, scale_m=0.01)
    model = build_model(config).model
    assert model.ntex == 1 and (model.tex_width[0], model.tex_height[0]) == (64, 64)
    stored = model.tex_data[: 64 * 64 * 3].reshape(64, 64, 3)
    assert np.array_equal(stored, texture_image(config.table.texture))
    textured = {model.material(i).name for i in np.flatnonzero((model.mat_texid >= 0).any(1))}
    assert textured == {"table", "floor"}
    table = model.material("table").id
    assert model.mat_texuniform[table] and np.allclose(model.mat_texrepeat[table], [4.0, 4.0])


# --- configs ----------------------------------------------------------------------------


@pytest.mark.parametrize("base", [None, "v1"])
def test_presets_over_v0_and_v1(base) -> None:
    textured = load_env_config("textured", base=base)
    assert textured.scene.table.texture.kind == "noise"
    assert not textured.sampling.skip_empty_views and not textured.sampling.render_object_region
    flicker = load_env_config("flicker", base=base)
    assert flicker.scene.render.flicker_depth == 0.3 and flicker.scene.render.flicker_hz == 100
    assert flicker.sampling == load_env_config(None, base=base).sampling.replace(
        flicker_frames_per_period=4
    )
    both = load_env_config(None, base=(base or "paper", "textured", "flicker"))
    assert both.scene.table.texture.kind == "noise" and both.scene.render.flicker_depth == 0.3
    # Among distractors on the texture the grouping keeps clutter's rules but refuses no
    # outline for its shade (the texture's events mix both polarities along it).
    clutter = load_env_config("clutter", base=base).perception
    mixed = load_env_config("textured+clutter", base=base).perception
    assert clutter.grouping.max_contrast_disagreement == 0.5
    assert mixed.grouping == clutter.grouping.replace(max_contrast_disagreement=1.0)
    assert mixed.heatmap.peak_threshold == 1.4 and mixed.tracking.velocity_aware


@pytest.mark.parametrize(
    ("flags", "named"),
    [
        ({"render_object_region": True}, r"sampling\.render_object_region assume"),
        ({"skip_empty_views": True}, r"sampling\.skip_empty_views assume"),
        (
            {"skip_empty_views": True, "render_object_region": True},
            r"sampling\.skip_empty_views and sampling\.render_object_region assume",
        ),
    ],
)
def test_texture_refuses_the_plain_table_speed_ups(flags, named) -> None:
    textured = {"scene": {"table": {"texture": {"kind": "wood"}}}}
    with pytest.raises(ConfigError, match=r"texture\.kind='wood' fires events.*" + named):
        load_env_config({**textured, "sampling": flags})
    load_env_config({"sampling": flags})  # a plain table takes them


def test_flicker_frame_interval() -> None:
    assert flicker_frame_substeps(100.0, 4, 0.002) == 1  # 2.5 ms between frames: one substep
    assert flicker_frame_substeps(100.0, 5, 0.002) == 1  # 2 ms exactly
    assert flicker_frame_substeps(100.0, 6, 0.002) == 0  # 1.67 ms: under a substep
    assert flicker_frame_substeps(50.0, 4, 0.002) == 2  # 5 ms: two whole substeps
    assert flicker_frame_substeps(100.0, 2, 0.001) == 5  # 5 ms exactly
    fine = {"scene": {"render": {"flicker_depth": 0.2}}}
    load_env_config({**fine, "sampling": {"flicker_frames_per_period": 5}})
    with pytest.raises(
        ConfigError,
        match=r"flicker_frames_per_period=6 frames in a period of scene\.render\.flicker_hz=100\.0"
        r" need frames closer than one physics substep \(scene\.physics_timestep_s=0\.002\)",
    ):
        load_env_config({**fine, "sampling": {"flicker_frames_per_period": 6}})
    # a steady light asks nothing of the frame rate
    load_env_config({"sampling": {"flicker_frames_per_period": 6}})
    with pytest.raises(ConfigError, match="flicker_depth"):
        RenderConfig(flicker_depth=0.6)


def test_light_gain() -> None:
    assert light_gain(0.0, 100.0, 0.3) == 1.0  # the peak, where a stream starts
    assert light_gain(0.005, 100.0, 0.3) == pytest.approx(0.7)  # half a period: the dip
    assert light_gain(0.0025, 100.0, 0.3) == pytest.approx(0.85)  # a quarter: half way
    assert light_gain(0.0125, 100.0, 0.4) == pytest.approx(0.8)  # 1.25 periods
    assert light_gain(0.0075, 50.0, 0.5) == pytest.approx(0.5732233)  # 1 - (1 + 2^-1/2) / 4
    assert light_gain(0.0123, 100.0, 0.0) == 1.0  # steady


# --- the sensor -------------------------------------------------------------------------


def test_flicker_frames_come_at_the_light_interval_carried_across_steps(make_env) -> None:
    config = {"scene": {"render": {"flicker_depth": 0.3, "flicker_hz": 50.0}}}
    env = make_env(config=config)
    env.reset(seed=0)
    sensor = env.unwrapped.sensor  # 50 Hz, 4 a period: a frame every 2 substeps at most
    still = np.zeros(6)
    assert sensor.plan(10, still) == ([2, 2, 2, 2, 2], 0)
    assert sensor.plan(3, still) == ([2], 1)
    assert sensor.plan(3, still) == ([1, 2], 0)
    assert sensor.plan(1, still) == ([], 1)


def test_a_still_camera_fires_under_flicker_and_not_under_steady_light(make_env) -> None:
    clean = {"dvs": "clean"}  # no noise: what fires is the light
    steady = make_env(config=clean)
    steady.reset(seed=0)
    steady.step(STILL)
    assert steady.unwrapped.sensor.frames_rendered == 1  # the reset's: a still scene renders none
    steady.step(STILL)
    assert len(steady.unwrapped._last_events) == 0
    lamp = {"scene": {"render": {"flicker_depth": 0.3}}}
    flicker = make_env(config={**clean, **lamp, "sampling": {"flicker_settle_s": 0.0}})
    flicker.reset(seed=0)
    flicker.step(STILL)
    sensor = flicker.unwrapped.sensor
    assert sensor.frames_rendered == 1 + 10  # a frame every 2 ms substep of the 20 ms step
    events = flicker.unwrapped._last_events
    # Unsettled, the stream starts at the light's peak (10 periods in); it dims by
    # ln(1 / 0.7) = 0.36 in log: every pixel fires one OFF event (threshold 0.2) in the first
    # half period, all at once, where the log of the frames at 2 and 4 ms (interpolated) is
    # 0.2 under the peak.
    t0 = 100_000
    assert flicker.unwrapped.scene.time_s == pytest.approx(t0 * 1e-6 + 0.02)  # one step on
    first = events[events["t"] < t0 + 5000]
    w, h = sensor.width, sensor.height
    assert len(first) == w * h and (first["p"] == 0).all()
    assert len(np.unique(first["y"].astype(int) * w + first["x"])) == w * h
    l2, l4 = (math.log(light_gain(t, 100.0, 0.3)) for t in (0.002, 0.004))
    crossing = t0 + 2000 + 2000 * (-0.2 - l2) / (l4 - l2)
    assert np.abs(first["t"] - crossing).max() < 5


def test_the_moving_camera_sees_the_texture(make_env) -> None:
    move = np.array([0.5, 0.0, 0.0, 0.0, -1.0], np.float32)
    counts = {}
    for name in (None, "textured"):
        env = make_env(config=name)
        env.reset(seed=0)
        env.step(STILL)
        counts[name] = sum(_events_of_step(env, move) for _ in range(3))
    assert counts["textured"] > 20 * max(counts[None], 1)


def test_the_pixels_settle_under_the_flicker_before_the_stream(make_env) -> None:
    # v2e's pixel (thresholds 0.2 +- 0.03) under a 0.36 swing of log intensity: the pixels
    # whose two thresholds add to less than the swing fire on every period, ON and OFF, still
    # camera or not; the steady light's leak and shot noise fire about 0.01 events/s a pixel.
    lamp = {"scene": {"render": {"flicker_depth": 0.3}}}
    counts = {}
    for name, config in (
        ("settled", lamp),  # a second of the lamp before the episode, by default
        ("unsettled", {**lamp, "sampling": {"flicker_settle_s": 0.0}}),
        ("steady", None),
    ):
        env = make_env(config=config)
        env.reset(seed=0)
        counts[name] = [_events_of_step(env, STILL) for _ in range(3)]
    assert all(n < 30 for n in counts["steady"])
    assert all(n > 1000 for n in counts["settled"])
    # From a standing start every pixel fires in the first period, and it takes a while to
    # settle; settled, the rate holds from the first step.
    assert counts["unsettled"][0] > 0.9 * 240 * 180
    assert max(counts["settled"]) < 1.5 * min(counts["settled"])
    assert counts["settled"][0] < 0.2 * counts["unsettled"][0]
