"""FrameRenderer: grayscale frames from a MuJoCo camera, lazy GL context, clear errors."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import cv2
import mujoco
import numpy as np
import pytest

from ebvs_gym.camera import FrameRenderer

W, H = 80, 60


def scene(offwidth: int = W, offheight: int = H) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """A dark box on a light plane, under a camera 1 m up looking straight down."""
    xml = f"""
    <mujoco>
      <visual>
        <global offwidth="{offwidth}" offheight="{offheight}"/>
        <quality offsamples="4" shadowsize="0"/>
        <headlight active="0"/>
      </visual>
      <worldbody>
        <light pos="0 0 3" dir="0 0 -1" directional="true" castshadow="false"/>
        <geom type="plane" size="3 3 0.1" rgba="0.8 0.8 0.8 1"/>
        <body name="box" mocap="true" pos="0 0 0.05">
          <geom type="box" size="0.08 0.08 0.05" rgba="0.05 0.05 0.05 1" contype="0"/>
        </body>
        <site name="marker" pos="-0.2 -0.2 0.05" size="0.05" rgba="0 0 0 1"/>
        <camera name="top" pos="0 0 1" fovy="45"/>
      </worldbody>
    </mujoco>
    """
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def dark_centroid(frame: np.ndarray) -> np.ndarray:
    """(x, y) centre of the pixels darker than half the brightest."""
    ys, xs = np.nonzero(frame < 0.5 * frame.max())
    return np.array([xs.mean(), ys.mean()])


@pytest.fixture
def renderer():
    model, data = scene()
    with FrameRenderer(model, data, "top", W, H) as r:
        yield r


def test_frame_is_float32_linear_intensity_with_the_box_dark_in_the_middle(renderer) -> None:
    frame = renderer.render()
    assert frame.shape == (H, W) and frame.dtype == np.float32
    assert frame.min() >= 0.0 and frame.max() <= 1.0
    assert frame[H // 2, W // 2] < 0.2  # the box
    assert frame[2, 2] > 0.5 and frame[H - 3, W - 3] > 0.5  # the plane
    np.testing.assert_allclose(dark_centroid(frame), [(W - 1) / 2, (H - 1) / 2], atol=0.5)
    assert frame[42:49, 21:28].min() > 0.5  # the black site marker is not drawn


def test_frames_follow_the_scene_with_row_zero_at_the_top(renderer) -> None:
    # MuJoCo's camera looks along -z with its image up along world +y here: a box moved
    # to +x appears to the right, one moved to +y appears higher (smaller row).
    centre = dark_centroid(renderer.render())
    renderer.data.mocap_pos[0] = [0.15, 0.0, 0.05]
    mujoco.mj_forward(renderer.model, renderer.data)
    right = dark_centroid(renderer.render())
    renderer.data.mocap_pos[0] = [0.0, 0.15, 0.05]
    mujoco.mj_forward(renderer.model, renderer.data)
    up = dark_centroid(renderer.render())
    assert right[0] > centre[0] + 5 and abs(right[1] - centre[1]) < 0.5
    assert up[1] < centre[1] - 5 and abs(up[0] - centre[0]) < 0.5


def test_render_into_out_and_rgb_agree(renderer) -> None:
    out = np.empty((H, W), np.float32)
    assert renderer.render(out=out) is out
    rgb = renderer.render_rgb()
    assert rgb.shape == (H, W, 3) and rgb.dtype == np.uint8
    gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY).astype(np.float32) / 255
    np.testing.assert_allclose(out, gray, atol=1e-6)
    with pytest.raises(ValueError, match="float32"):
        renderer.render(out=np.empty((H, W), np.float64))


def test_a_region_renders_those_pixels_of_the_full_frame_and_leaves_the_rest(renderer) -> None:
    renderer.data.mocap_pos[0] = [0.12, -0.05, 0.05]
    mujoco.mj_forward(renderer.model, renderer.data)
    full = renderer.render()
    for x0, y0, x1, y1 in [(0, 0, W, H), (40, 10, 75, 50), (3, 0, 9, 60)]:
        out = np.full((H, W), -1.0, np.float32)
        assert renderer.render(out, (x0, y0, x1, y1)) is out
        inside = out[y0:y1, x0:x1]
        assert np.count_nonzero(inside != full[y0:y1, x0:x1]) <= 0.01 * inside.size
        inside[:] = -1.0
        assert (out == -1.0).all()  # nothing outside the region was touched
    for bad in [(0, 0, 0, 10), (10, 5, 5, 20), (0, 0, W + 1, H), (-1, 0, 10, 10)]:
        with pytest.raises(ValueError, match="inside the"):
            renderer.render(np.empty((H, W), np.float32), bad)
    with pytest.raises(ValueError, match="pass out"):
        renderer.render(region=(0, 0, 10, 10))


def test_context_is_created_lazily_and_closed_idempotently() -> None:
    model, data = scene()
    renderer = FrameRenderer(model, data, "top", W, H)
    assert not renderer.has_context
    renderer.render()
    assert renderer.has_context
    renderer.close()
    renderer.close()
    assert not renderer.has_context
    assert renderer.render().shape == (H, W)  # reopens
    with renderer:
        pass
    assert not renderer.has_context


def test_bad_construction_is_rejected() -> None:
    model, data = scene(offwidth=64, offheight=48)
    with pytest.raises(ValueError, match="offwidth"):
        FrameRenderer(model, data, "top", W, H)
    with pytest.raises(ValueError, match="no camera 'side'"):
        FrameRenderer(model, data, "side", 64, 48)


def test_mujoco_imported_with_glfw_gives_the_backend_error() -> None:
    script = textwrap.dedent(
        """
        import mujoco  # imported first, with MUJOCO_GL=glfw
        from ebvs_gym.camera import FrameRenderer
        model = mujoco.MjModel.from_xml_string(
            '<mujoco><worldbody><camera name="c"/></worldbody></mujoco>')
        renderer = FrameRenderer(model, mujoco.MjData(model), "c", 32, 32)
        try:
            renderer.render()
        except RuntimeError as exc:
            print("ERROR:", exc)
        print("CONTEXT:", renderer.has_context)
        """
    )
    env = {**os.environ, "MUJOCO_GL": "glfw"}
    done = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert "ERROR: mujoco was imported with the 'glfw' GL backend" in done.stdout
    assert "MUJOCO_GL=egl" in done.stdout
    assert "CONTEXT: False" in done.stdout
