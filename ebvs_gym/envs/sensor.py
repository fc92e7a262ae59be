"""The event sensor on the arm: renders frames at an adaptive rate and turns them into events.

It joins three pieces of :mod:`ebvs_gym.camera` for one scene: the frame renderer, the event
simulator and the adaptive sampling rule, and tells the env how to cut a control step into
physics chunks with a frame at the end of each, so a still scene costs (almost) nothing and a
moving one gets a frame whenever an edge could have moved a pixel.
"""

from __future__ import annotations

import numpy as np

from ebvs_gym.camera import (
    DVSConfig,
    EventSimulator,
    FrameRenderer,
    SamplingConfig,
    frames_for_interval,
    image_motion_bound_px_per_s,
)
from ebvs_gym.events import empty_events
from ebvs_gym.sim import Scene

__all__ = ["EventSensor"]


class EventSensor:
    """Frames and events from the scene's flange camera ("event_camera")."""

    def __init__(self, scene: Scene, dvs: DVSConfig, sampling: SamplingConfig):
        self.scene = scene
        self.sampling = sampling
        cam = scene.config.camera
        self.width, self.height = cam.width, cam.height
        self.renderer = FrameRenderer(scene.model, scene.data, "event_camera", self.width, self.height)
        self.simulator = EventSimulator(dvs, self.width, self.height)
        self.frames_rendered = 0
        self._chunks: list[np.ndarray] = []
        self._frame: np.ndarray | None = None

    def reset(self, seed: int) -> None:
        """Start the sensor on the current scene at the current time (one frame)."""
        self._frame = self._render()
        self.simulator.reset(self._frame, self._time_us(), seed=seed)
        self._chunks = []

    def schedule(self, n_substeps: int, commanded_twist: np.ndarray) -> list[int]:
        """Cut ``n_substeps`` physics steps into chunks, each ending with a frame.

        Returns an empty list when nothing in view moves: no frame is needed.
        """
        scene = self.scene
        f, _, _ = scene.intrinsics
        twist = np.maximum(np.abs(commanded_twist), np.abs(scene.camera_twist()))
        speed = image_motion_bound_px_per_s(
            twist,
            depth_m=max(scene.camera_height_m() - scene.object_top_center()[2], 0.05),
            focal_px=f,
            sensor_size=(self.width, self.height),
            object_velocity=scene.object_velocity(),
        )
        dt = n_substeps * scene.model.opt.timestep
        n_frames = min(frames_for_interval(speed, dt, self.sampling), n_substeps)
        if n_frames == 0:
            return []
        edges = np.linspace(0, n_substeps, n_frames + 1).round().astype(int)
        return [int(k) for k in np.diff(edges) if k > 0]

    def capture(self) -> None:
        """Render a frame now and keep the events since the previous one."""
        self._frame = self._render()
        self._chunks.append(self.simulator.step(self._frame, self._time_us()))

    def advance(self) -> None:
        """Move the sensor's clock to now without a new frame (noise still fires)."""
        self._chunks.append(self.simulator.step(self._frame, self._time_us()))

    def collect(self) -> np.ndarray:
        """The events captured since the last call, sorted by time."""
        chunks, self._chunks = self._chunks, []
        if not chunks:
            return empty_events()
        return chunks[0] if len(chunks) == 1 else np.concatenate(chunks)

    @property
    def last_frame(self) -> np.ndarray | None:
        return self._frame

    def close(self) -> None:
        self.renderer.close()

    def _render(self) -> np.ndarray:
        self.frames_rendered += 1
        return self.renderer.render()

    def _time_us(self) -> int:
        return round(self.scene.time_s * 1e6)
