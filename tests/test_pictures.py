"""The pictures a person reads: the env's composite (and so ebvs-eval's video), ebvs-eval's
path plot, ebvs-train's learning curve and ebvs-perceive's video."""

from types import SimpleNamespace

import gymnasium as gym
import matplotlib.figure
import numpy as np
import pytest
from ebvs_gym.policies import Phase
from ebvs_gym.train import pictures, records
from ebvs_gym.train.train import plot_learning_curve

import ebvs_gym
from ebvs_gym.envs import render
from ebvs_gym.perception import EventPipeline
from ebvs_gym.perception.cli import composite_frame, time_label
from ebvs_gym.perception.config import PerceptionConfig
from ebvs_gym.sim import Region
from ebvs_gym.testing import Trajectory, polygon_events, regular_polygon

W, H, S = 240, 180, render.SCALE
TITLE = 22  # the title bar's rows


def panels(picture):
    """scene, events, heat-map, SAVE of a composite."""
    h, w = S * H, S * W
    return picture[:h, :w], picture[:h, w:], picture[h:, :w], picture[h:, w:]


def has_colour(image, colour, tol=12):
    return bool((np.abs(image.astype(int) - colour).max(axis=-1) <= tol).any())


@pytest.fixture(scope="module")
def moving_env():
    """A Pick env whose camera has moved over a triangle for a few steps."""
    env = gym.make(
        ebvs_gym.ENV_IDS[0], obs_mode="features", shape="triangle", render_mode="rgb_array"
    )
    env.reset(seed=0)
    u = env.unwrapped
    u.scene.object.set("triangle", 0.06, 0.05, u.scene.gripper.center()[:2], 0.4)
    u.sensor.reset(seed=7)
    u.perception.reset()
    move = np.array([0.3, 0.2, 0.0, 0.0, -1.0], np.float32)
    for i in range(15):
        env.step(move if i % 10 < 5 else -move * np.array([1, 1, 1, 1, -1], np.float32))
    yield env
    env.close()


def test_the_composite_shows_its_save_panel(moving_env):
    picture = moving_env.render()
    assert picture.dtype == np.uint8 and picture.shape == (2 * S * H, 2 * S * W, 3)
    save_raw = moving_env.unwrapped.perception.surfaces()[2]
    assert np.count_nonzero(save_raw) > 10  # the test's premise: virtual events to show
    save = panels(picture)[3][TITLE:]
    assert save.std() > 5  # not blank
    # Every mark of the SAVE image, the oldest virtual events too, stands out of the background.
    colours, counts = np.unique(save.reshape(-1, 3), axis=0, return_counts=True)
    background = colours[counts.argmax()].astype(int)
    ys, xs = np.nonzero(save_raw[TITLE // S :])
    contrast = np.abs(save[S * ys, S * xs].astype(int) - background).max(axis=-1)
    assert contrast.min() >= 100
    for colour in (render.DESIRED_COLOUR, render.CORNER_COLOUR, render.CENTROID_COLOUR):
        assert has_colour(save, colour), colour  # p_cc, the corners, the newest p_voc


def test_every_panel_has_a_title_bar(moving_env):
    picture = moving_env.render()
    for panel in panels(picture):
        bar = panel[:TITLE]
        assert (bar.min(axis=-1) > 200).sum() > 30  # white text ...
        assert np.median(bar) < 150  # ... on a dark bar, also over the white event frame


def composite(**kwargs):
    rng = np.random.default_rng(0)
    save = np.zeros((H, W), np.uint8)
    save[90, 120] = 255
    surfaces = np.stack([np.zeros((H, W), np.uint8), np.zeros((H, W), np.uint8), save])
    args = dict(
        scene_rgb=rng.integers(0, 255, (H, W, 3), dtype=np.uint8),
        events=None,
        surfaces=surfaces,
        corners=np.array([[60.0, 60.0], [180.0, 60.0], [120.0, 150.0]]),
        centroid=np.array([120.0, 90.0]),
        desired=np.array([100.0, 100.0]),
        sensor_size=(W, H),
    )
    return render.composite_view(**{**args, **kwargs})


def test_the_composite_writes_the_simulated_time():
    a, b, none = composite(time_s=1.25), composite(time_s=7.5), composite()
    differ = np.argwhere((a != b).any(axis=-1))
    assert len(differ)
    assert differ[:, 0].max() < TITLE and differ[:, 1].min() > S * W // 2  # the clock, top right
    assert not np.array_equal(a[:TITLE], none[:TITLE])


def test_tracked_and_detected_corners_look_different():
    tracked, detected = composite(tracking=True), composite(tracking=False)
    x = y = S * 60  # the first corner, in the events panel
    box = (slice(y - 8, y + 9), slice(S * W + x - 8, S * W + x + 9))
    assert not np.array_equal(tracked[box], detected[box])


def test_save_image_grows_and_colours_virtual_events():
    save = np.zeros((H, W), np.uint8)
    save[10, 10] = 255
    image = render.save_image(save)
    assert image.shape == (H, W, 3)
    assert (image[9:12, 9:12] == render.CENTROID_COLOUR).all()
    assert (image[13, 13] == render.BACKGROUND).all()
    apart = render.save_image(np.array([[1, 0, 0, 96, 0, 0, 160]], np.uint8))[0].astype(int)
    assert np.abs(apart[0] - render.BACKGROUND).max() >= 100  # the oldest virtual event
    assert tuple(apart[3]) == render.DESIRED_COLOUR and tuple(apart[6]) == render.CORNER_COLOUR


# -- ebvs-eval's path plot -------------------------------------------------------------------
@pytest.fixture
def figures(monkeypatch):
    """The figures saved during a test, still open (savefig is spied on)."""
    saved = []
    original = matplotlib.figure.Figure.savefig

    def spy(self, *args, **kwargs):
        saved.append(self)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", spy)
    return saved


def fake_env(top):
    scene = SimpleNamespace(
        workspace=Region(0.25, 1.25, -0.6, 0.6),
        object=SimpleNamespace(top_center=lambda: np.array([*top, 0.05])),
    )
    return SimpleNamespace(
        unwrapped=SimpleNamespace(scene=scene, config=SimpleNamespace(control_period_s=0.02))
    )


def episode(phases_xy):
    path = [(float(x), float(y), int(p)) for p, (x, y) in phases_xy]
    return records.EpisodeResult(
        shape="triangle", seed=0, success=True, grasp_error_mm=1.0, n_switch=0, n_switch_total=0,
        steps=len(path), time_s=0.02 * len(path), wall_s=1.0, failure="", frames_rendered=0,
        path=path,
    )  # fmt: skip


def overlap(a, b):
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_the_path_plot_shows_every_phase(tmp_path, figures):
    top = np.array([0.8, -0.2])
    rng = np.random.default_rng(0)
    steps = [(Phase.EXPLORE, (0.5 + 0.01 * i, 0.2)) for i in range(30)]
    steps += [(Phase.REACH, top + np.array([0.3 - 0.01 * i, 0.0])) for i in range(30)]
    for phase, n in ((Phase.CALIBRATE, 8), (Phase.ALIGN, 5), (Phase.DESCEND, 20), (Phase.LIFT, 10)):
        steps += [(phase, top + rng.normal(0, 0.002, 2)) for _ in range(n)]
    # Pick and place's phases (the place's path kept near the object here).
    for phase, n in ((Phase.CARRY, 6), (Phase.PLACE, 6), (Phase.RELEASE, 3)):
        steps += [(phase, top + rng.normal(0, 0.002, 2)) for _ in range(n)]
    out = tmp_path / "path.png"
    pictures.plot_path(episode(steps), fake_env(top), out)
    assert out.stat().st_size > 10_000
    (fig,) = figures
    by_title = {ax.get_title(): ax for ax in fig.axes}
    timeline = by_title["phase against time"]
    names = [t.get_text() for t in timeline.get_yticklabels()]
    assert names == [p.name.lower() for p in Phase]
    assert len(timeline.collections) == len(Phase)  # a bar per phase
    zoom = by_title["close-up at the object"]
    x0, x1 = zoom.get_xlim()
    assert x1 - x0 <= 200  # mm: align, descend and lift are spread out, not under a marker
    offsets = 1000 * (np.array([xy for p, xy in steps if p >= Phase.ALIGN]) - top)
    assert np.all((offsets > x0) & (offsets < x1))
    # The legend is off every axes that holds data.
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert len(legends) == 1
    fig.canvas.draw()
    box = legends[0].get_window_extent()
    for ax in (by_title["triangle, seed 0: the cups' path"], zoom, timeline):
        assert not overlap(box, ax.get_window_extent())


def test_the_path_plot_of_a_trained_agent(tmp_path, figures):
    """No phases: the path is drawn in one colour, with no timeline."""
    steps = [(-1, (0.5 + 0.01 * i, 0.2)) for i in range(30)]
    out = tmp_path / "path.png"
    pictures.plot_path(episode(steps), fake_env(np.array([0.8, 0.2])), out)
    assert out.exists()
    assert not any(ax.get_title() == "phase against time" for ax in figures[0].axes)


# -- ebvs-train's learning curve -------------------------------------------------------------
def test_the_learning_curve_legend_is_off_the_axes(tmp_path, figures):
    (tmp_path / "eval").mkdir()
    steps = np.array([1000, 2000, 3000])
    np.savez(
        tmp_path / "eval" / "evaluations.npz",
        timesteps=steps,
        results=np.array([[-10.0, -12.0], [-5.0, -4.0], [-1.0, -2.0]]),
        successes=np.array([[1.0, 1.0], [0.0, 1.0], [1.0, 1.0]]),
    )
    assert plot_learning_curve(tmp_path).exists()
    (fig,) = figures
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert len(legends) == 1  # one legend, naming the success rate of the right axis too
    assert "evaluation success rate" in [t.get_text() for t in legends[0].get_texts()]
    fig.canvas.draw()
    box = legends[0].get_window_extent()
    assert not any(overlap(box, ax.get_window_extent()) for ax in fig.axes)


# -- ebvs-perceive's video -------------------------------------------------------------------
def test_perceive_shows_the_time_since_the_recording_began():
    epoch_us = 1_700_000_000_000_000
    assert time_label(epoch_us + 1_500_000, epoch_us) == "t = 1.500 s"
    assert time_label(epoch_us, epoch_us) == "t = 0.000 s"
    assert time_label(None, epoch_us) == "t = -"


def test_perceive_frames_keep_their_size_and_have_title_bars():
    ev = polygon_events(regular_polygon(4, 25, 0.3), Trajectory((80.0, 70.0), (50.0, 20.0)), 0.1)
    ev["t"] += 1_000_000
    pipe = EventPipeline(PerceptionConfig(), width=W, height=H)
    pipe.reset(start_us=int(ev["t"][0]))
    pipe.process(ev)
    start = int(ev["t"][0])
    frame = composite_frame(pipe, ev, scale=2, start_us=start)
    assert frame.shape == (2 * H, 3 * 2 * W, 3)
    bar = frame[: 13 * 2]
    assert np.median(bar) > 40  # a grey bar, also over the black panels
    assert (bar.min(axis=-1) > 200).sum() > 100  # white titles
    # The time, relative to the start, is all that differs with another start.
    other = composite_frame(pipe, ev, scale=2, start_us=start - 2_000_000)
    differ = np.argwhere((frame != other).any(axis=-1))
    assert len(differ) and differ[:, 0].max() < 13 * 2 and differ[:, 1].max() < 2 * W
