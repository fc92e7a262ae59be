"""The MuJoCo scene: UR10, flange event camera, twin suction cups, table and prism objects.

Usage::

    from ebvs_gym.sim import Scene, SceneConfig
    scene = Scene(SceneConfig())
    scene.object.set("pentagon", 0.065, 0.04, (0.8, 0.1), 0.3)
    scene.arm.command_twist([0.05, 0, 0, 0, 0, 0])  # camera frame (OpenCV axes), m/s, rad/s
    scene.step(10)                                  # ten 2 ms physics substeps
    scene.gripper.center(), scene.object.top_center()

See :mod:`ebvs_gym.sim.scene` for the frames and the composition, :mod:`ebvs_gym.sim.robot`
for the inner loop, :mod:`ebvs_gym.sim.gripper` for suction gating, :mod:`ebvs_gym.sim.prism`
and :mod:`ebvs_gym.sim.meshes` for the object and its resizing, :mod:`ebvs_gym.sim.distractors`
for the clutter beside it (``SceneConfig.clutter``), :mod:`ebvs_gym.sim.model` for the model
and :mod:`ebvs_gym.sim.shapes` for the shape registry (``register_shape``: a new prism is one
entry).
"""

from ebvs_gym.sim.config import (
    TWIST_AXES,
    ArmConfig,
    CameraMountConfig,
    ClutterConfig,
    GripperConfig,
    InnerLoopConfig,
    ObjectConfig,
    PrismConfig,
    RenderConfig,
    SceneConfig,
    TableConfig,
)
from ebvs_gym.sim.distractors import Distractor, Distractors
from ebvs_gym.sim.gripper import SuctionGripper
from ebvs_gym.sim.prism import PrismObject
from ebvs_gym.sim.region import Region
from ebvs_gym.sim.robot import REFERENCES, ArmController
from ebvs_gym.sim.scene import Scene
from ebvs_gym.sim.shapes import PAPER_SHAPES, Shape, register_shape, shape_names

__all__ = [
    "PAPER_SHAPES",
    "REFERENCES",
    "TWIST_AXES",
    "ArmConfig",
    "ArmController",
    "CameraMountConfig",
    "ClutterConfig",
    "Distractor",
    "Distractors",
    "GripperConfig",
    "InnerLoopConfig",
    "ObjectConfig",
    "PrismConfig",
    "PrismObject",
    "Region",
    "RenderConfig",
    "Scene",
    "SceneConfig",
    "Shape",
    "SuctionGripper",
    "TableConfig",
    "register_shape",
    "shape_names",
]
