"""The event sensor on the arm: renders frames at an adaptive rate and turns them into events.

It joins three pieces of :mod:`ebvs_gym.camera` for one scene: the frame renderer, the event
simulator and the adaptive sampling bound, and tells the env how to cut a control step into
physics chunks with a frame at the end of each, so a still scene costs (almost) nothing and a
moving one gets a frame just before any edge could have moved more than a pixel. Under a
flickering light (``scene.render.flicker_depth``) each frame is dimmed by the light's gain at
its time, and frames come at least ``sampling.flicker_frames_per_period`` times a period,
moving or not.
"""

from __future__ import annotations

import math

import numpy as np

from ebvs_gym.camera import (
    DVSConfig,
    EventSimulator,
    FrameRenderer,
    SamplingConfig,
    flicker_frame_substeps,
    footprint_on_plane,
    image_motion_bound_px_per_s,
    points_near_image,
)
from ebvs_gym.envs.config import MIN_DEPTH_M
from ebvs_gym.events import empty_events
from ebvs_gym.sim import Scene
from ebvs_gym.sim.model import EVENT_CAMERA_GEOM_GROUPS

__all__ = ["EventSensor", "light_gain"]

# Image motion per control step below this fraction of the per-frame limit counts as still:
# servo jitter must not accumulate into frames forever.
STILL_FRACTION = 0.01
# A resting object jitters at about 0.1 mm/s on its soft contacts: below 1 mm/s (under a
# pixel per second of image motion) its term of the motion bound is skipped.
RESTING_SPEED_M_S = 1e-3
# The object's image box is widened by this much before it is rendered alone: its edge pixels
# (partly covered, multisampled) and a rounding of the projection stay inside.
REGION_MARGIN_PX = 2.0


def light_gain(time_s: float, flicker_hz: float, depth: float) -> float:
    """The light's intensity over its peak at ``time_s``: 1 - depth (1 - cos 2 pi f t) / 2.

    A lamp on mains current i ~ sin(pi f t) (f twice the mains frequency) emits ~ i^2 =
    (1 - cos 2 pi f t) / 2; its phosphor or filament keeps a steady part, so only ``depth``
    of the light follows the current. The peak is at t = 0, where a stream starts.
    """
    return 1.0 - depth * (1.0 - math.cos(2.0 * math.pi * flicker_hz * time_s)) / 2.0


class EventSensor:
    """Frames and events from the scene's flange camera ("event_camera")."""

    def __init__(self, scene: Scene, dvs: DVSConfig, sampling: SamplingConfig):
        self.scene = scene
        self.sampling = sampling
        cam = scene.config.camera
        self.width, self.height = cam.width, cam.height
        self.renderer = FrameRenderer(
            scene.model,
            scene.data,
            "event_camera",
            self.width,
            self.height,
            mesh_versions=lambda: scene.object.meshes.versions,
            geom_groups=EVENT_CAMERA_GEOM_GROUPS,
        )
        self.simulator = EventSimulator(dvs, self.width, self.height)
        self.frames_rendered = 0
        self._chunks: list[np.ndarray] = []
        self._frame = np.zeros((self.height, self.width), np.float32)  # rendered in place
        # The box outside of which the stored frame is plain table (maybe empty), or None
        # where that is not known; see _render.
        self._table_outside: np.ndarray | None = None
        self._motion_px = 0.0  # image motion since the last frame (px), carried across steps
        self._since_frame = 0  # physics substeps since the last frame, carried across steps
        # sampling.min_frame_interval_us in whole substeps (frames fall between them): at
        # least one, which is all the default asks (100 µs; a substep lasts 100 µs or more).
        substep_us = scene.model.opt.timestep * 1e6
        interval = round(sampling.min_frame_interval_us / substep_us, 9)  # 4000 / 2000: 2
        self._min_frame_substeps = max(1, math.ceil(interval))
        self._time_us = 0
        render = scene.config.render
        self._flicker = (render.flicker_hz, render.flicker_depth)
        # Under a flickering light: the most substeps between frames, and the frame the
        # simulator sees (the light's gain times the rendered one, which stays as rendered
        # for the partial renders); math.inf and the rendered frame under a steady light.
        self._light_substeps: float = math.inf
        self._lit = self._frame
        if render.flicker_depth > 0.0:
            self._light_substeps = max(
                1,
                flicker_frame_substeps(
                    render.flicker_hz, sampling.flicker_frames_per_period, scene.model.opt.timestep
                ),
            )
            self._lit = np.zeros_like(self._frame)

    def reset(self, seed: int) -> None:
        """Start the sensor on the current scene at the current time (one frame)."""
        self.frames_rendered = 0
        self._table_outside = None
        self._render()
        self._time_us = self._now_us()
        self.simulator.reset(self._lit_frame(), self._time_us, seed=seed)
        if self._lit is not self._frame:
            self._settle_under_flicker(seed)
        self._chunks = []
        self._motion_px = 0.0
        self._since_frame = 0

    def plan(self, n_substeps: int, commanded_twist: np.ndarray) -> tuple[list[int], int]:
        """Cut ``n_substeps`` physics steps into chunks that each end with a frame.

        The image motion since the last frame is carried across control steps, and a frame is
        taken at the last substep before it would exceed ``max_pixel_motion_per_frame``, but
        never sooner than ``min_frame_interval_us`` after the last one (also carried across
        steps). A scene that has stopped gets one closing frame, then none: a still scene
        costs nothing, except under a flickering light, where a frame comes at least every
        flicker frame interval (carried across steps too). Returns the chunk lengths and the
        substeps left after the last frame.
        """
        scene = self.scene
        twists = np.stack([commanded_twist, scene.camera_twist()])  # the step's runs between
        twist = np.abs(twists).max(axis=0)
        object_velocity = scene.object.velocity()[:3]
        if not np.any(np.abs(object_velocity) > RESTING_SPEED_M_S):
            object_velocity = None
        top_depth = scene.camera_height_m() - self._highest_top_m()
        speed = self._motion_bound(twist, top_depth, object_velocity)
        limit = self.sampling.max_pixel_motion_per_frame
        if self.sampling.skip_empty_views:
            # Twice the step's motion: a bound over the sensor, a little low just outside it.
            duration = n_substeps * scene.model.opt.timestep
            margin = 2.0 * speed * duration + limit
            edges = self._edge_motion_bound(twists, object_velocity, margin, duration)
            speed = min(speed, edges)
        per_substep = speed * scene.model.opt.timestep
        gap, carried = self._min_frame_substeps, self._since_frame
        light = self._light_substeps
        if per_substep * n_substeps < STILL_FRACTION * limit and light == math.inf:
            # It has just stopped: close the motion with a frame (once the interval allows).
            if self._motion_px > 0.0 and carried + n_substeps >= gap:
                self._motion_px, self._since_frame = 0.0, 0
                return [n_substeps], 0
            self._since_frame = carried + n_substeps
            return [], n_substeps
        chunks, since_frame = [], 0
        for _ in range(n_substeps):
            if (
                (self._motion_px + per_substep > limit or carried + since_frame >= light)
                and since_frame > 0
                and carried + since_frame >= gap
            ):
                chunks.append(since_frame)
                self._motion_px, since_frame, carried = 0.0, 0, 0
            self._motion_px += per_substep
            since_frame += 1
        # The next substep would exceed: frame now.
        due = self._motion_px + per_substep > limit or carried + since_frame >= light
        if due and carried + since_frame >= gap:
            chunks.append(since_frame)
            self._motion_px, since_frame, carried = 0.0, 0, 0
        self._since_frame = carried + since_frame
        return chunks, since_frame

    def capture(self) -> None:
        """Render a frame now and keep the events since the previous one."""
        self._render()
        self._time_us = self._now_us()
        self._chunks.append(self.simulator.step(self._lit_frame(), self._time_us))

    def advance(self) -> None:
        """Move the sensor's clock to now without a new render (noise still fires; a
        flickering light dims the still frame to its gain now)."""
        self._time_us = self._now_us()
        self._chunks.append(self.simulator.step(self._lit_frame(), self._time_us))

    def collect(self) -> np.ndarray:
        """The events captured since the last call, sorted by time."""
        chunks, self._chunks = self._chunks, []
        if not chunks:
            return empty_events()
        return chunks[0] if len(chunks) == 1 else np.concatenate(chunks)

    @property
    def time_us(self) -> int:
        """The sensor's clock: the last frame's time, or the end of the last still step."""
        return self._time_us

    @property
    def still(self) -> bool:
        """No image motion is pending since the last frame."""
        return self._motion_px == 0.0

    def close(self) -> None:
        self.renderer.close()

    def _motion_bound(
        self,
        twist: np.ndarray,
        min_depth_m: float,
        object_velocity: np.ndarray | None,
        max_depth_m: float = np.inf,
        region_px: tuple[float, float, float, float] | None = None,
    ) -> float:
        """The image speed bound (px/s) of scene points in ``region_px`` (the sensor)."""
        scene = self.scene
        f, cx, cy = scene.intrinsics
        return image_motion_bound_px_per_s(
            twist[:3],
            twist[3:],
            min_depth_m=max(min_depth_m, MIN_DEPTH_M),
            focal_px=f,
            width=self.width,
            height=self.height,
            principal_point_px=(cx, cy),
            object_velocity_m_s=None
            if object_velocity is None
            else scene.sensor_pose()[0].T @ object_velocity,
            max_depth_m=max(max_depth_m, MIN_DEPTH_M),
            region_px=region_px,
        )

    def _edge_motion_bound(
        self,
        twists: np.ndarray,
        object_velocity: np.ndarray | None,
        margin_px: float,
        duration_s: float,
    ) -> float:
        """The image speed bound (px/s) of the edges that may be in view within the step.

        The matte, evenly lit table changes nothing where it fills the view: only the
        object's and the distractors' edges and the table top's border fire events. Each body
        counts over the box of its projected corners widened by ``margin_px`` (the step's
        motion), over the range of its corners' depths in the step, under the camera's motion
        relative to it (an attached object is still in the image); a border in view counts
        over the sensor at the table's depth. 0 when none can show. ``twists`` (2, 6): the
        commanded and the current camera twist, which the step's runs between.
        """
        scene = self.scene
        twist = np.abs(twists).max(axis=0)
        bodies = [(scene.object.corners(), object_velocity)]
        distractors = scene.distractors
        for i in range(len(distractors)):
            velocity = distractors.velocity(i)
            moving = np.any(np.abs(velocity) > RESTING_SPEED_M_S)
            bodies.append((distractors.corners(i), velocity if moving else None))
        bounds = [
            self._body_motion_bound(corners, velocity, twists, margin_px, duration_s)
            for corners, velocity in bodies
        ]
        if not self._table_fills_view(margin_px):
            bounds.append(self._motion_bound(twist, scene.camera_height_m(), None))
        return max(bounds, default=0.0)

    def _body_motion_bound(
        self,
        corners: np.ndarray,
        velocity: np.ndarray | None,
        twists: np.ndarray,
        margin_px: float,
        duration_s: float,
    ) -> float:
        """The image speed bound (px/s) of a body with these ``corners`` (world) moving at
        ``velocity`` (None: resting), 0 if it cannot show within the step."""
        twist = np.abs(twists).max(axis=0)
        rotation, centre = self.scene.sensor_pose()
        pixels = self.scene.project(corners)
        if np.isnan(pixels).any():  # a corner behind the camera: the body anywhere
            return self._motion_bound(twist, 0.0, velocity)
        if not points_near_image(pixels, self.width, self.height, margin_px):
            return 0.0
        relative = twist.copy()
        if velocity is not None:
            relative[:3] = np.abs(twists[:, :3] - rotation.T @ velocity).max(axis=0)
        depths = (corners - centre) @ rotation[:, 2]
        change = relative[2] * duration_s
        low, high = pixels.min(axis=0) - margin_px, pixels.max(axis=0) + margin_px
        region = (low[0], high[0], low[1], high[1])
        return self._motion_bound(
            relative, depths.min() - change, None, depths.max() + change, region
        )

    def _table_fills_view(self, margin_px: float) -> bool:
        """The table top covers the view widened by ``margin_px``: no border of it shows."""
        scene = self.scene
        f, cx, cy = scene.intrinsics
        footprint = footprint_on_plane(
            *scene.sensor_pose(), f, (cx, cy), self.width, self.height, margin_px
        )
        return footprint is not None and bool(np.all(scene.table_top.contains(footprint)))

    def _render(self) -> None:
        """Bring ``self._frame`` to the current state.

        With ``sampling.render_object_region``, while the table top fills the view, only the
        pixels that can differ from the last frame are rendered: the object's image box now
        and where it was (what lies outside both is plain table in both frames). The result
        is pixel for pixel a full render's; anywhere else the whole frame is rendered.
        """
        self.frames_rendered += 1
        if not self.sampling.render_object_region:
            self.renderer.render(self._frame)
            return
        now = self._object_box()
        known = self._table_outside
        if now is None or not self._table_fills_view(1.0):
            self.renderer.render(self._frame)
            self._table_outside = None
            return
        if known is None:
            self.renderer.render(self._frame)
        else:
            region = _union(known, now)
            if _is_empty(region):  # nothing but table, before and now: the frame holds
                self._table_outside = now
                return
            self.renderer.render(self._frame, tuple(region))
        self._table_outside = now

    def _highest_top_m(self) -> float:
        """The height of the highest point of the object and the distractors (m)."""
        distractors = self.scene.distractors
        tops = [distractors.corners(i)[:, 2].max() for i in range(len(distractors))]
        return max([self.scene.object.top_center()[2], *tops])

    def _object_box(self) -> np.ndarray | None:
        """The pixel box ``(x0, y0, x1, y1)`` of the object and the distractors now, each
        widened by the region margin and clipped to the sensor (empty out of view); None with
        a corner behind the camera."""
        distractors = self.scene.distractors
        box = self._box(self.scene.object.corners())
        for i in range(len(distractors)):
            if box is None:
                break
            other = self._box(distractors.corners(i))
            box = None if other is None else _union(box, other)
        return box

    def _box(self, corners: np.ndarray) -> np.ndarray | None:
        """The pixel box of these world points, as `_object_box` makes it."""
        pixels = self.scene.project(corners)
        if np.isnan(pixels).any():
            return None
        low = np.floor(pixels.min(axis=0) - REGION_MARGIN_PX).clip(0)
        high = np.ceil(pixels.max(axis=0) + REGION_MARGIN_PX + 1).clip(
            None, [self.width, self.height]
        )
        return np.array([low[0], low[1], high[0], high[1]], dtype=int)

    def _settle_under_flicker(self, seed: int) -> None:
        """Run the pixels under the flickering light for ``sampling.flicker_settle_s`` before
        now, its events dropped: a sensor switched on under the lamp long before the episode,
        not one whose every pixel starts at the peak's level (which fires them all at once)."""
        now = self._time_us
        interval = round(self._light_substeps * self.scene.model.opt.timestep * 1e6)
        frames = math.ceil(self.sampling.flicker_settle_s * 1e6 / interval)
        times = now - interval * np.arange(frames, -1, -1)
        self._time_us = int(times[0])
        self.simulator.reset(self._lit_frame(), self._time_us, seed=seed)
        for t in times[1:]:
            self._time_us = int(t)
            self.simulator.step(self._lit_frame(), self._time_us)

    def _lit_frame(self) -> np.ndarray:
        """The rendered frame under the light at the sensor's time (itself under a steady
        light): linear rendering, so dimming the light scales every pixel alike."""
        if self._lit is not self._frame:
            gain = light_gain(self._time_us * 1e-6, *self._flicker)
            np.multiply(self._frame, np.float32(gain), out=self._lit)
        return self._lit

    def _now_us(self) -> int:
        return round(self.scene.time_s * 1e6)


def _is_empty(box: np.ndarray) -> bool:
    return bool(box[0] >= box[2] or box[1] >= box[3])


def _union(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest box holding boxes ``a`` and ``b`` (either may be empty)."""
    if _is_empty(a):
        return b
    if _is_empty(b):
        return a
    return np.concatenate([np.minimum(a[:2], b[:2]), np.maximum(a[2:], b[2:])])
