"""Grayscale linear-intensity frames from a MuJoCo camera, rendered offscreen through EGL.

The GL context is created on the first render, not at construction (Gymnasium's
AsyncVectorEnv builds a throw-away env in the parent before it forks, and no GL state may
cross a fork), and freed by :meth:`FrameRenderer.close`.

The renderer talks to MuJoCo's low-level API (one ``MjvScene``/``MjrContext`` reused,
``mjr_readPixels`` into a preallocated buffer), which is a little faster than
``mujoco.Renderer`` and allocates nothing per frame. ``render(out, region=...)`` renders only
a pixel box of the image, through the sub-frustum of the camera that sees exactly that box,
into the same pixels of ``out`` (pixel for pixel what a full render gives there; about 4x
cheaper for a box of a sixth of the image). Multisampling is the model's
``visual/quality/offsamples`` (4 by default: the sub-pixel edge ramps that event timing needs);
the offscreen buffer, ``visual/global/offwidth`` x ``offheight``, should equal the sensor size,
since its whole area is resolved on every read.

MuJoCo's fixed-function lighting writes linear values without gamma encoding, so the 8-bit
framebuffer divided by 255 is taken as linear intensity.
"""

from __future__ import annotations

from collections.abc import Callable
from types import TracebackType

import cv2
import mujoco
import numpy as np

from ebvs_gym.gl import check_gl_backend

__all__ = ["FrameRenderer"]


class FrameRenderer:
    """Renders a named MuJoCo camera to grayscale frames (and RGB images for videos).

    Args:
        model: the MuJoCo model; its offscreen buffer must hold ``width`` x ``height``.
        data: the MuJoCo data whose state is rendered (read at each render).
        camera: the name of a camera of ``model``.
        width: image width in pixels.
        height: image height in pixels.
        shadows: render shadows; off by default (about 30x the cost on Mesa's CPU renderer,
            and a moving shadow is a moving edge). Planar reflections are always off, and
            sites (markers, not matter) are not drawn.
        mesh_versions: for a model whose mesh vertices change at run time (the scene's prisms
            are rescaled in place), a callable returning a version count per mesh id; meshes
            whose count changed are re-uploaded before the next render.
        geom_groups: draw only the geoms of these groups (None: MuJoCo's default, 0 to 2);
            skipping geoms the camera never sees is free speed on a CPU renderer.

    Raises:
        ValueError: no camera of that name, a size that is not positive, or an offscreen
            buffer smaller than the image.

    Example::

        with FrameRenderer(model, data, "event_camera", 240, 180) as renderer:
            frame = renderer.render()          # float32 (180, 240), linear intensity in [0, 1]
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        camera: str,
        width: int,
        height: int,
        *,
        shadows: bool = False,
        mesh_versions: Callable[[], np.ndarray] | None = None,
        geom_groups: tuple[int, ...] | None = None,
    ) -> None:
        if width <= 0 or height <= 0:
            raise ValueError(f"image size must be positive, got {width} x {height}")
        camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if camera_id < 0:
            names = [model.camera(i).name for i in range(model.ncam)]
            raise ValueError(f"the model has no camera {camera!r}; cameras: {names}")
        buffer_w, buffer_h = model.vis.global_.offwidth, model.vis.global_.offheight
        if buffer_w < width or buffer_h < height:
            raise ValueError(
                f"the model's offscreen buffer is {buffer_w} x {buffer_h}, smaller than the "
                f'{width} x {height} image; set <visual><global offwidth="{width}" '
                f'offheight="{height}"/></visual> (or model.vis.global_.offwidth/offheight '
                "before the first render)"
            )
        self.model = model
        self.data = data
        self.width = int(width)
        self.height = int(height)
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = camera_id
        self._shadows = shadows
        self._rgb = np.empty((self.height, self.width, 3), np.uint8)  # bottom-up, as GL reads
        self._gray = np.empty((self.height, self.width), np.uint8)
        self._gl_context: mujoco.GLContext | None = None
        self._mjr_context: mujoco.MjrContext | None = None
        self._scene: mujoco.MjvScene | None = None
        self._option = mujoco.MjvOption()
        self._mesh_versions = mesh_versions
        self._uploaded_versions: np.ndarray | None = None
        self._option.sitegroup[:] = 0
        if geom_groups is not None:
            self._option.geomgroup[:] = 0
            self._option.geomgroup[list(geom_groups)] = 1

    @property
    def has_context(self) -> bool:
        """Whether the GL context exists (created by the first render, freed by close)."""
        return self._gl_context is not None

    def render(
        self, out: np.ndarray | None = None, region: tuple[int, int, int, int] | None = None
    ) -> np.ndarray:
        """Render the camera's current view as linear intensity.

        Args:
            out: optional float32 (H, W) array to write into.
            region: ``(x0, y0, x1, y1)``, render only the pixels ``out[y0:y1, x0:x1]`` (the
                rest of ``out``, which is then required, keeps its values).

        Returns:
            float32 (H, W) frame in [0, 1], row 0 at the top (``out`` when given).

        Raises:
            RuntimeError: mujoco uses a GL backend that needs a display.
            ValueError: ``out`` has the wrong shape or dtype, a region without ``out``, or a
                region that is empty or not inside the image.
        """
        if out is None:
            if region is not None:
                raise ValueError("a region is rendered into an out frame; pass out")
            out = np.empty((self.height, self.width), np.float32)
        elif out.shape != (self.height, self.width) or out.dtype != np.float32:
            raise ValueError(
                f"out must be float32 of shape {(self.height, self.width)}, "
                f"got {out.dtype} of shape {out.shape}"
            )
        box = (0, 0, self.width, self.height) if region is None else region
        x0, y0, x1, y1 = (int(v) for v in box)
        if not (0 <= x0 < x1 <= self.width and 0 <= y0 < y1 <= self.height):
            raise ValueError(
                f"region {region} is not a non-empty box (x0, y0, x1, y1) inside the "
                f"{self.width} x {self.height} image"
            )
        rgb, gray = self._draw(x0, y0, x1, y1)
        cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY, dst=gray)
        # GL rows run bottom-up: flip while scaling to [0, 1].
        np.multiply(gray[::-1], np.float32(1.0 / 255.0), out=out[y0:y1, x0:x1])
        return out

    def render_rgb(self) -> np.ndarray:
        """Render the camera's current view in colour (for videos).

        Returns:
            uint8 (H, W, 3) RGB image, row 0 at the top.

        Raises:
            RuntimeError: mujoco uses a GL backend that needs a display.
        """
        rgb, _ = self._draw(0, 0, self.width, self.height)
        return rgb[::-1].copy()

    def close(self) -> None:
        """Free the GL resources; safe to call more than once. A later render reopens them."""
        if self._mjr_context is not None:
            if self._gl_context is not None:
                self._gl_context.make_current()
            self._mjr_context.free()
            self._mjr_context = None
        if self._gl_context is not None:
            self._gl_context.free()
            self._gl_context = None
        self._scene = None

    def __enter__(self) -> FrameRenderer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __del__(self) -> None:
        # An EGL context left open prints errors at interpreter exit; close() is idempotent.
        # GL may already be torn down at interpreter exit: nothing left to free then. (No
        # contextlib here: module globals may be gone by then, builtins are not.)
        try:  # noqa: SIM105
            self.close()
        except Exception:
            pass

    def _open(self) -> None:
        check_gl_backend()
        self._gl_context = mujoco.GLContext(self.width, self.height)
        self._gl_context.make_current()
        self._scene = mujoco.MjvScene(self.model, maxgeom=max(1000, 2 * self.model.ngeom))
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self._shadows
        self._scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        self._mjr_context = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._mjr_context)
        if self._mesh_versions is not None:  # the new context holds the meshes as they are now
            self._uploaded_versions = self._mesh_versions()

    def _upload_changed_meshes(self) -> None:
        """Re-upload meshes whose vertices the model's owner changed since the last render."""
        versions = self._mesh_versions()
        for mesh_id in np.flatnonzero(versions != self._uploaded_versions):
            mujoco.mjr_uploadMesh(self.model, self._mjr_context, int(mesh_id))
        self._uploaded_versions = versions

    def _draw(self, x0: int, y0: int, x1: int, y1: int) -> tuple[np.ndarray, np.ndarray]:
        """Render the image's box ``[x0, x1) x [y0, y1)`` (row 0 at the top) of the current
        state; return views of the RGB and gray buffers that hold it (bottom-up rows)."""
        if self._gl_context is None:
            self._open()
        else:
            self._gl_context.make_current()
            if self._mesh_versions is not None:
                self._upload_changed_meshes()
        mujoco.mjv_updateScene(
            self.model, self.data, self._option, None, self._camera,
            mujoco.mjtCatBit.mjCAT_ALL, self._scene,
        )  # fmt: skip
        width, height = x1 - x0, y1 - y0
        if (width, height) != (self.width, self.height):
            self._narrow_frustum(x0, y0, x1, y1)
        rect = mujoco.MjrRect(0, 0, width, height)
        rgb = self._rgb.reshape(-1)[: height * width * 3].reshape(height, width, 3)
        mujoco.mjr_render(rect, self._scene, self._mjr_context)
        mujoco.mjr_readPixels(rgb, None, rect, self._mjr_context)
        return rgb, self._gray.reshape(-1)[: height * width].reshape(height, width)

    def _narrow_frustum(self, x0: int, y0: int, x1: int, y1: int) -> None:
        """Point the scene's camera at the sub-frustum through the image box: a viewport of
        the box's size then shows exactly those pixels of the full image."""
        camera = self._scene.camera[0]
        bottom, top = camera.frustum_bottom, camera.frustum_top
        # MuJoCo takes a zero half-width from the viewport's aspect (setView, render_gl3.c).
        half = camera.frustum_width or 0.5 * self.width / self.height * (top - bottom)
        left = camera.frustum_center - half
        per_x, per_y = 2.0 * half / self.width, (top - bottom) / self.height
        new_left, new_right = left + per_x * x0, left + per_x * x1
        new_bottom, new_top = (
            bottom + per_y * (self.height - y1),
            bottom + per_y * (self.height - y0),
        )
        for eye in self._scene.camera:  # both eyes: a mono render averages them
            eye.frustum_center = 0.5 * (new_left + new_right)
            eye.frustum_width = 0.5 * (new_right - new_left)
            eye.frustum_bottom, eye.frustum_top = new_bottom, new_top
