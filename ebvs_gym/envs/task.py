"""The tasks: object sampling, success, failure and reward (panda-gym's task split).

A task reads ground truth from the scene: rewards may use it (they are not observations),
and so do success and the paper's grasp error.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ebvs_gym.envs.config import TaskConfig
from ebvs_gym.sim import Scene
from ebvs_gym.sim.distractors import draw_distractors
from ebvs_gym.sim.shapes import PAPER_SHAPES, get_shape, shape_names

__all__ = [
    "PickAndPlaceTask",
    "PickTask",
    "ReachTask",
    "Task",
    "TaskStatus",
    "alignment_error_rad",
    "shape_choices",
    "signed_alignment_rad",
]


# The "staged" scheme's length scales: nearness is linear out to STAGED_FAR_M and sharp within
# STAGED_NEAR_M.
STAGED_FAR_M = 0.8
STAGED_NEAR_M = 0.02


def staged_nearness(distance_m: float) -> float:
    """1 at distance 0, 0 from STAGED_FAR_M on: linear far out, sharp within STAGED_NEAR_M."""
    far = 1.0 - min(distance_m / STAGED_FAR_M, 1.0)
    near = 1.0 - float(np.tanh(distance_m / STAGED_NEAR_M))
    return 0.5 * (far + near)


def shape_choices() -> tuple[str, ...]:
    """The envs' ``shape=`` values: every registered shape, and ``"random"`` (one of the
    paper's three, drawn as published)."""
    return (*shape_names(), "random")


def signed_alignment_rad(cup_yaw: float, center_xy: np.ndarray, vertices_xy: np.ndarray) -> float:
    """Signed angle (rad) from the cup axis to the nearest grasp direction (paper, eq. for θ).

    The paper aligns the line through both cups with the line from the object's centroid to
    a corner; every corner of a regular prism is equally far, and the cup pair is symmetric
    under a half turn, so the angle is taken modulo π, to the nearest corner direction.
    """
    offsets = np.asarray(vertices_xy) - np.asarray(center_xy)
    directions = np.arctan2(offsets[:, 1], offsets[:, 0])
    diff = (directions - cup_yaw + np.pi / 2) % np.pi - np.pi / 2
    return float(diff[np.argmin(np.abs(diff))])


def alignment_error_rad(cup_yaw: float, center_xy: np.ndarray, vertices_xy: np.ndarray) -> float:
    """Unsigned angle (rad) between the cup axis and the nearest grasp direction."""
    return abs(signed_alignment_rad(cup_yaw, center_xy, vertices_xy))


@dataclass
class TaskStatus:
    """What a task says of the current state."""

    success: bool
    failure: str | None
    reward: float
    terms: dict[str, float] = field(default_factory=dict)


class Task:
    """Samples the object and judges the episode; subclasses define success and reward."""

    def __init__(self, config: TaskConfig, scene: Scene, shape: str, reward_mode: str):
        if shape not in (*scene.object.shapes, "random"):
            raise ValueError(
                f"shape={shape!r} is not one of {', '.join((*scene.object.shapes, 'random'))}"
            )
        self.config = config
        self.scene = scene
        self.shape = shape
        self.reward_mode = reward_mode
        self.np_random = np.random.default_rng()  # replaced by the env's stream at reset
        self.current_shape = PAPER_SHAPES[0]
        self.grasp_error_mm = float("nan")

    def reset(self) -> None:
        """Place a new object (:meth:`_draw`), then, with ``scene.clutter`` on, the
        distractors: drawn last from the same stream, so that a seed's object (and place
        target) are those of the plain scene."""
        self._draw()
        if self.scene.distractors.slots:
            others = [s for s in self.scene.object.shapes if s != self.current_shape]
            layout = draw_distractors(
                self.np_random,
                self.scene.config.clutter,
                self.scene.sampling_region,
                self._keep_out(),
                others,
            )
            self.scene.distractors.place(layout)

    @property
    def target_shape(self) -> str:
        """The shape the task names as the one to pick (the drawn object's): what a
        controller may be told to tell it from the distractors, which are of other shapes."""
        return self.current_shape

    def _draw(self) -> None:
        """The object: shape, size, position anywhere reachable, yaw.

        ``"random"`` draws one of the paper's three shapes (PAPER_SHAPES, with the stream and
        order published: seeded episodes stay the same); a shape's size range is its
        registry entry's, else ``TaskConfig.circumradius_range_m``.
        """
        cfg, rng = self.config, self.np_random
        random = self.shape == "random"
        self.current_shape = str(rng.choice(PAPER_SHAPES)) if random else self.shape
        radius_range = get_shape(self.current_shape).circumradius_range_m
        xy = self.scene.sampling_region.sample(rng)
        self.scene.object.set(
            self.current_shape,
            circumradius_m=float(rng.uniform(*(radius_range or cfg.circumradius_range_m))),
            height_m=float(rng.uniform(*cfg.height_range_m)),
            xy_m=xy,
            yaw_rad=float(rng.uniform(-np.pi, np.pi)),
        )
        self.grasp_error_mm = float("nan")
        self._initial_height = float(self.scene.object.pose()[0][2])

    def _keep_out(self) -> list[tuple[np.ndarray, float]]:
        """Circles (centre xy, radius) the distractors keep clear of: the object's footprint."""
        obj = self.scene.object
        return [(obj.pose()[0][:2], obj.circumradius_m)]

    # -- geometry shared by both tasks ----------------------------------------------------
    def cups_to_top_xy_m(self) -> float:
        """Distance in the table plane from the cups' centre to the top-face centre."""
        return float(
            np.linalg.norm(self.scene.gripper.center()[:2] - self.scene.object.top_center()[:2])
        )

    def cups_to_top_m(self) -> float:
        """Distance in 3-D from the cups' centre to the top-face centre (the grasp point)."""
        return float(np.linalg.norm(self.scene.gripper.center() - self.scene.object.top_center()))

    def alignment_error_rad(self) -> float:
        top = self.scene.object.top_center()[:2]
        return alignment_error_rad(
            self.scene.gripper.axis_yaw(), top, self.scene.object.vertices_xy()
        )

    def failure(self) -> str | None:
        """Why the episode failed, or None."""
        if self.scene.gripper.suction and self.scene.gripper.on_distractor():
            return "wrong_object"
        if not self.scene.object.in_workspace():
            return "object_left_workspace"
        if self.scene.object.toppled():
            return "object_toppled"
        if self.scene.arm_touches_table(cups_included=self.config.cups_touching_table_fail):
            return "arm_hit_table"
        return None

    def pose_cost_terms(self) -> dict[str, float]:
        """The "cost" scheme's planar terms (<= 0): distance, precision and alignment."""
        cfg, distance = self.config, self.cups_to_top_xy_m()
        return {
            "distance": -cfg.distance_weight * min(distance / 0.1, 3.0),
            "precision": -cfg.precision_weight * float(np.tanh(distance / 0.01)),
            "alignment": -cfg.alignment_weight * self.alignment_error_rad() / (np.pi / 4),
        }

    def max_step_cost(self) -> float:
        """The most a step can cost under the "cost" scheme (a failure must cost more than a
        whole episode of them)."""
        cfg = self.config
        return 3.0 * cfg.distance_weight + cfg.precision_weight + 2.0 * cfg.alignment_weight

    def pose_staged_terms(self, distance_m: float) -> dict[str, float]:
        """The "staged" scheme's pose terms (>= 0): nearness to the grasp point on two scales
        (linear over the workspace, tanh within a few centimetres) and alignment."""
        cfg = self.config
        return {
            "distance": cfg.distance_weight * staged_nearness(distance_m),
            "alignment": cfg.alignment_weight * (1.0 - self.alignment_error_rad() / (np.pi / 2)),
        }

    def max_step_reward(self) -> float:
        """The most a step can pay under the "staged" scheme (success must pay more than the
        rest of an episode of them)."""
        return self.config.distance_weight + self.config.alignment_weight

    def lift_m(self, attached: bool) -> float:
        """How far the held object rose from where it rested (m; below 0 pressed into the
        table); 0 while not attached."""
        return float(self.scene.object.pose()[0][2]) - self._initial_height if attached else 0.0

    def record_grasp(self) -> dict[str, float]:
        """Take the paper's e_grasp when the cups first attach (cups' centre to centroid);
        the reward's "grasp" term of that step (-grasp_error_weight x e_grasp in mm), if any.
        """
        if not (np.isnan(self.grasp_error_mm) and self.scene.gripper.attached()):
            return {}
        self.grasp_error_mm = 1000.0 * self.cups_to_top_xy_m()
        weight = self.config.grasp_error_weight
        return {"grasp": -weight * self.grasp_error_mm} if weight > 0 else {}

    def evaluate(self, dt_s: float) -> TaskStatus:
        raise NotImplementedError

    def _finish(self, success: bool, failure: str | None, terms: dict[str, float]) -> TaskStatus:
        cfg = self.config
        if success:
            terms["success"] = cfg.success_bonus
        if failure is not None:
            terms["failure"] = -cfg.failure_penalty
        reward = float(success) if self.reward_mode == "sparse" else float(sum(terms.values()))
        return TaskStatus(success, failure, reward, {f"reward_{k}": v for k, v in terms.items()})


class PickTask(Task):
    """The paper's task: explore, reach, align, descend, grasp with both cups and lift."""

    def evaluate(self, dt_s: float) -> TaskStatus:
        cfg, scene = self.config, self.scene
        grasp = self.record_grasp()
        cups, top = scene.gripper.center(), scene.object.top_center()
        distance = self.cups_to_top_m()
        contacts = scene.gripper.contacts()
        attached = scene.gripper.attached()
        lift = self.lift_m(attached)
        lifted = float(np.clip(lift / cfg.lift_height_m, 0.0, 1.0))
        if cfg.reward_scheme == "cost":
            terms = self._cost_terms(attached, lifted, cups[2] - top[2])
        elif cfg.reward_scheme == "staged":
            terms = self._staged_terms(attached, lift, distance)
        else:
            terms = {
                "distance": -cfg.distance_weight * distance / 0.1,
                "alignment": -cfg.alignment_weight * self.alignment_error_rad() / (np.pi / 4),
                "contact": cfg.contact_weight * (contacts[0] + contacts[1]) / 2,
                "lift": cfg.lift_weight * lifted,
            }
        success = attached and lift >= cfg.lift_height_m
        return self._finish(success, None if success else self.failure(), {**terms, **grasp})

    def _cost_terms(self, attached: bool, lifted: float, height_m: float) -> dict[str, float]:
        """Two stages: before attaching, the pose and height costs plus 2 x stage_weight;
        attached, stage_weight x the share of the lift still to go (always less)."""
        cfg = self.config
        if attached:
            return {"stage": -cfg.stage_weight * (1.0 - lifted)}
        return {
            "stage": -2.0 * cfg.stage_weight,
            **self.pose_cost_terms(),
            "height": -cfg.height_weight * float(np.clip(height_m / 0.1, 0.0, 3.0)),
        }

    def max_step_cost(self) -> float:
        cfg = self.config
        return super().max_step_cost() + 2.0 * cfg.stage_weight + 3.0 * cfg.height_weight

    def _staged_terms(self, attached: bool, lift_m: float, distance_m: float) -> dict[str, float]:
        """Before attaching: nearness of the cups' centre to the top-face centre (in 3-D: the
        descent pays as the approach does), alignment and the cups' contacts; attached: the
        stage and the lift, signed (an object pressed into the table costs, so that the first
        millimetre up pays), never below what a step before attaching can pay."""
        cfg = self.config
        if attached:
            return {"stage": cfg.stage_weight, "lift": self._staged_lift(lift_m, cfg.lift_weight)}
        contacts = self.scene.gripper.contacts()
        return {
            **self.pose_staged_terms(distance_m),
            "contact": cfg.contact_weight * (contacts[0] + contacts[1]) / 2,
        }

    def _staged_lift(self, lift_m: float, weight: float) -> float:
        """``weight`` x the lift's share, signed (pressing costs), never so low that a held
        step pays less than the most a step before attaching can."""
        lifted = float(np.clip(lift_m / self.config.lift_height_m, -1.0, 1.0))
        floor = self._max_staged_before_attaching() - self.config.stage_weight
        return max(weight * lifted, floor)

    def _max_staged_before_attaching(self) -> float:
        return super().max_step_reward() + self.config.contact_weight

    def max_step_reward(self) -> float:
        cfg = self.config
        return max(self._max_staged_before_attaching(), cfg.stage_weight + cfg.lift_weight)


class ReachTask(Task):
    """The easier sub-task: hold the cups over the top-face centre, aligned, for a while."""

    def reset(self) -> None:
        super().reset()
        self._held_s = 0.0

    def evaluate(self, dt_s: float) -> TaskStatus:
        cfg = self.config
        distance = self.cups_to_top_xy_m()
        angle = self.alignment_error_rad()
        inside = (
            distance <= cfg.reach_position_tolerance_m
            and np.degrees(angle) <= cfg.reach_angle_tolerance_deg
        )
        self._held_s = self._held_s + dt_s if inside else 0.0
        if cfg.reward_scheme == "cost":
            terms = self.pose_cost_terms()
        elif cfg.reward_scheme == "staged":
            terms = self.pose_staged_terms(distance)
        else:
            terms = {
                "distance": -cfg.distance_weight * distance / 0.1,
                "alignment": -cfg.alignment_weight * angle / (np.pi / 4),
            }
        success = self._held_s >= cfg.reach_hold_s - 1e-9
        return self._finish(success, None if success else self.failure(), terms)


# Pick and place: the object is at rest when its centroid moves slower than this and turns
# slower than that, and on the table when its lowest point is within ON_TABLE_M of the top.
REST_SPEED_M_S = 0.005
REST_SPIN_RAD_S = 0.1
ON_TABLE_M = 0.003
TARGET_DRAWS = 1000  # rejection sampling of the target: far more than ever needed


class PickAndPlaceTask(PickTask):
    """The paper's whole task: Pick, then carry the object to a target on the table and set
    it down (issue 24).

    The target is drawn after the object, from the same stream (the object's placement is
    Pick's for the same seed): uniform over the sampling region (where the arm reaches tool
    down, the object held or not), at least ``place_min_distance_m`` from the object's start.
    The object is released when the cups stop holding it (suction off or contact lost); its
    release height is its lowest point's height at the last step it was held. It is placed
    once released (suction off) after a grasp, resting upright on the table, not dropped from
    higher than ``place_drop_height_m``, its top-face centre within ``place_tolerance_m`` of
    the target in the table plane; ``place_error_mm`` is that distance when it first comes to
    rest after each release, and at success.
    """

    def _draw(self) -> None:
        super()._draw()
        cfg, rng = self.config, self.np_random
        start = np.asarray(self.scene.object.pose()[0][:2])
        for _ in range(TARGET_DRAWS):
            xy = self.scene.sampling_region.sample(rng)
            if np.linalg.norm(xy - start) >= cfg.place_min_distance_m:
                break
        else:  # the sampling region is smaller than the minimum distance allows
            raise RuntimeError(
                f"no place target {cfg.place_min_distance_m} m from the object in "
                f"{TARGET_DRAWS} draws: lower task.place_min_distance_m"
            )
        self.target_xy = np.asarray(xy, dtype=np.float64)
        self.place_error_mm = float("nan")
        self.release_height_m = float("nan")
        self._held_lowest_m = float("nan")
        self._ever_attached = False
        self._was_attached = False
        self._awaiting_rest = False

    def _keep_out(self) -> list[tuple[np.ndarray, float]]:
        """The object's footprint and the place target's (where the object will lie)."""
        return [*super()._keep_out(), (self.target_xy, self.scene.object.circumradius_m)]

    # -- geometry -------------------------------------------------------------------------
    def object_to_target_xy_m(self) -> float:
        """Distance in the table plane from the top-face centre to the target."""
        return float(np.linalg.norm(self.scene.object.top_center()[:2] - self.target_xy))

    def lowest_point_m(self) -> float:
        """Height of the object's lowest corner over the table top (m)."""
        return float(self.scene.object.corners()[:, 2].min())

    def at_rest(self) -> bool:
        velocity = self.scene.object.velocity()
        return bool(
            np.linalg.norm(velocity[:3]) < REST_SPEED_M_S
            and np.linalg.norm(velocity[3:]) < REST_SPIN_RAD_S
        )

    def dropped(self) -> bool:
        """The last release let the object go higher than the drop height."""
        return bool(self.release_height_m > self.config.place_drop_height_m)

    def placed(self) -> bool:
        """Released after a grasp (suction off), upright on the table, not dropped, within the
        tolerance of the target; at rest or not."""
        scene = self.scene
        return (
            self._ever_attached
            and not scene.gripper.suction
            and not scene.gripper.attached()
            and not self.dropped()
            and not scene.object.toppled()
            and self.lowest_point_m() <= ON_TABLE_M
            and self.object_to_target_xy_m() <= self.config.place_tolerance_m
        )

    # -- the step ---------------------------------------------------------------------------
    def evaluate(self, dt_s: float) -> TaskStatus:
        cfg, scene = self.config, self.scene
        grasp = self.record_grasp()
        attached = scene.gripper.attached()
        if attached:
            self._ever_attached = True
            self._held_lowest_m = self.lowest_point_m()
        elif self._was_attached:  # released in this step: where it was when last held
            self.release_height_m = self._held_lowest_m
            self._awaiting_rest = True
        self._was_attached = attached
        if self._awaiting_rest and not attached and self.at_rest():
            self.place_error_mm = 1000.0 * self.object_to_target_xy_m()
            self._awaiting_rest = False
        distance = self.object_to_target_xy_m()
        lift = self.lift_m(attached)
        lifted = float(np.clip(lift / cfg.lift_height_m, 0.0, 1.0))
        # Near the target the lift is no longer wanted: setting the object down is.
        at_target = distance <= cfg.place_tolerance_m
        lowered = 1.0 - float(np.clip(self.lowest_point_m() / cfg.lift_height_m, 0.0, 1.0))
        placed = self.placed()
        if cfg.reward_scheme == "cost":
            terms = self._place_cost_terms(attached, placed, lifted, lowered, at_target, distance)
        elif cfg.reward_scheme == "staged":
            terms = self._place_staged_terms(attached, placed, lift, lowered, at_target, distance)
        else:
            terms = {
                "distance": -cfg.distance_weight * self.cups_to_top_xy_m() / 0.1,
                "alignment": -cfg.alignment_weight * self.alignment_error_rad() / (np.pi / 4),
                "contact": cfg.contact_weight * sum(scene.gripper.contacts()) / 2,
                "lift": cfg.lift_weight * lifted * (not at_target),
                "place_distance": -cfg.distance_weight * distance / 0.1 * self._ever_attached,
            }
        success = placed and self.at_rest()
        if success:  # where it lies now, however it came to rest there
            self.place_error_mm = 1000.0 * distance
        failure = None
        if not success:
            failure = "object_dropped" if self.dropped() else self.failure()
        return self._finish(success, failure, {**terms, **grasp})

    def _place_cost_terms(
        self,
        attached: bool,
        placed: bool,
        lifted: float,
        lowered: float,
        at_target: bool,
        distance_m: float,
    ) -> dict[str, float]:
        """Three stages, each step dearer than any of the next's: picking (Pick's costs before
        attaching, with 3 x stage_weight), carrying (attached: stage_weight, plus up to
        stage_weight for the distance to the target and half of it for the clearance: the lift
        still to go away from the target, the height still to lower at it) and placed
        (released on the target, coming to rest: half the stage_weight)."""
        s = self.config.stage_weight
        if placed:
            return {"stage": -0.5 * s}
        if attached:
            clearance = (1.0 - lowered) if at_target else (1.0 - lifted)
            return {
                "stage": -s,
                "place_distance": -s * (1.0 - staged_nearness(distance_m)),
                "clearance": -0.5 * s * clearance,
            }
        cups, top = self.scene.gripper.center(), self.scene.object.top_center()
        return {**self._cost_terms(False, 0.0, cups[2] - top[2]), "stage": -3.0 * s}

    def max_step_cost(self) -> float:
        return super().max_step_cost() + self.config.stage_weight

    def _place_staged_terms(
        self,
        attached: bool,
        placed: bool,
        lift_m: float,
        lowered: float,
        at_target: bool,
        distance_m: float,
    ) -> dict[str, float]:
        """Picking pays as Pick before attaching; carrying, stage_weight and a third of
        lift_weight each for the lift (signed, as Pick's: pressing the object into the table
        costs, never below what a step before attaching pays; whole at the target, where it
        is no longer wanted), the nearness to the target and, at it, the lowering; placed pays
        both weights whole, the most a step pays (Pick's attached maximum)."""
        cfg = self.config
        if placed:
            return {"stage": cfg.stage_weight, "place": cfg.lift_weight}
        if attached:
            third = cfg.lift_weight / 3.0
            return {
                "stage": cfg.stage_weight,
                "lift": third if at_target else self._staged_lift(lift_m, third),
                "place_distance": third * staged_nearness(distance_m),
                "lower": third * (lowered if at_target else 0.0),
            }
        return self._staged_terms(False, 0.0, self.cups_to_top_m())
