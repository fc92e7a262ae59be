"""The paper's EBVS controller as a scripted policy with Stable-Baselines3's `predict`.

The policy owns the switching strategy (explore, reach, align, descend, lift; and on
EBVSPickAndPlace-v1 carry, place and release); perception
owns heat-map detection versus corner tracking and counts N_switch. The policy sees only the
non-privileged "features" (or "dict") observation: perception output and proprioception.
"""

from __future__ import annotations

import enum
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from ebvs_gym.configs import config_path
from ebvs_gym.policies.control_law import (
    ibvs_twist,
    rotation_compensation,
    saturate,
    wrap_to_period,
)
from ebvs_gym.policies.geometry import PIXEL_ORIGINS, ServoGeometry
from gymnasium import spaces

from ebvs_gym.config import Config, bounds, choices
from ebvs_gym.envs.estimate import goal_offset_m, target_offset_m
from ebvs_gym.envs.features import FeatureLayout
from ebvs_gym.envs.search import SweepPlan
from ebvs_gym.perception.polygon import circumcentre, polygon_centroid, rotation_to_far_corner

if TYPE_CHECKING:
    import gymnasium as gym

__all__ = ["EBVSPolicy", "EBVSPolicyConfig", "Phase"]

STALLED_AFTER_S = 0.3  # a calibration turn that has not moved for this long has ended


class Phase(enum.IntEnum):
    """The switching strategy's phases (paper, Fig. 6 and Algorithm 1)."""

    EXPLORE = 0
    REACH = 1
    ALIGN = 2
    DESCEND = 3
    LIFT = 4
    CALIBRATE = 5  # ours: a turn about the cups' axis that finds p_cc (calibrate_turn_deg)
    # Pick and place (the paper's Place stage; observations with the target block): carry the
    # object planar at the lift height over the target, lower it until it touches the table,
    # release and rise.
    CARRY = 6
    PLACE = 7
    RELEASE = 8


@dataclass(frozen=True)
class EBVSPolicyConfig(Config):
    """Gains and speeds of the scripted controller (ours unless noted)."""

    # Explore: the paper drives toward random virtual targets p_vr (impl at 0.03 m/s); we sweep
    # the region in lanes as wide as the view (ebvs_gym.envs.search), faster, so an object
    # anywhere is found within 15 s, slowing once the heat-map shows a peak.
    # How the features' pixel entries are read: "sensor_centre" is how the env writes them;
    # "principal_point" (half a pixel off) is how the published tables were made, the default.
    pixel_origin: str = field(default="principal_point", metadata=choices(*PIXEL_ORIGINS))
    explore_speed_m_s: float = field(default=0.15, metadata=bounds(0.0, 1.0))
    explore_slow_speed_m_s: float = field(default=0.04, metadata=bounds(0.0, 1.0))
    # How far the view's edge passes the region's border at the sweep's lane ends (ours: 0,
    # the published sweep, whose view just reaches it; configs/policy/clutter.yaml: an
    # object centred at the border is otherwise seen cut, a corner at a time).
    sweep_past_border_m: float = field(default=0.0, metadata=bounds(0.0, 1.0))
    target_reached_m: float = field(default=0.03, metadata=bounds(0.0, 1.0))
    contiguity_threshold: int = field(default=3, metadata=bounds(1, 100))  # C_th, paper
    # Reach: V = -λ L⁺ e (paper), saturated; centred within 1.5 px (impl: 3 px, which is
    # 5 mm at the working height) for a few steps.
    gain_per_s: float = field(default=3.0, metadata=bounds(0.0, 100.0))
    # The point the reach servos the object onto: the paper's p_cc, where the cups' centre
    # projects at the nominal object depth; or the image centre (ours, look then move), where
    # the goal estimate does not depend on the depth (its error is the object's image offset
    # from the centre times the depth's error over f; docs/learning.md), the descent then
    # following that estimate, kept in the world by the arm's kinematics, onto the object
    # from wherever it starts (the cups 6 cm off the axis; ``descend_centring_within_m``
    # gates only p_cc's refreshed estimates).
    servo_point: str = field(default="p_cc", metadata=choices("p_cc", "image_centre"))
    # Lower while reaching (ours; 0, the paper's reach at the working height): this much
    # downward speed added to the reach's and the align's twists while the cups are above
    # ``reach_lowering_floor_m`` (over the table), so the descent has begun when they end.
    reach_lowering_speed_m_s: float = field(default=0.0, metadata=bounds(0.0, 1.0))
    reach_lowering_floor_m: float = field(default=0.30, metadata=bounds(0.0, 1.0))
    reach_speed_m_s: float = field(default=0.15, metadata=bounds(0.0, 1.0))
    centred_px: float = field(default=1.5, metadata=bounds(0.1, 100.0))
    centred_steps: int = field(default=5, metadata=bounds(1, 1000))
    lost_after_s: float = field(default=0.4, metadata=bounds(0.0, 10.0))
    # Once lost, explore again from a new sweep where the camera is (the published
    # behaviour), or go on with the sweep left (ours, configs/policy/clutter.yaml: among
    # distractors an object lost at the view's border would restart the sweep there forever).
    resume_sweep: bool = False
    # Once lost, sweep on this long before reaching for anything again (ours: 0, the
    # published behaviour; configs/policy/clutter.yaml: a distractor seen in part at the
    # view's edge, reached for and dropped, would pull the camera back again and again).
    sweep_on_after_loss_s: float = field(default=0.0, metadata=bounds(0.0, 30.0))
    # While the object is out of sight in REACH, stand still (the published behaviour) or
    # keep the last twist (ours, configs/policy/clutter.yaml): a still camera sees nothing
    # new, so a corner that faded when the sweep stopped stays faded until the object is lost.
    coast_while_unseen: bool = False
    # A polygon has at least three corners; with fewer in view the object is cut off (ours).
    min_corners: int = field(default=3, metadata=bounds(1, 16))
    # The point servoed onto p_cc: the paper's mean of the corners ("mean", perception's
    # centroid), or the centre of the circle through them ("circumcentre", ours): the paper's
    # prisms are cyclic, so a missed corner does not pull it (a pentagon seen with three
    # corners puts their mean 20 px off). Where no circle fits within the residual (a false
    # corner, part of the object out of view, or a polygon no circle passes through: the
    # kite seen by its four corners), the corners' mean is first brought to the image centre
    # (partial_view_patience_s, below); after that wait ``unfitted_centre`` is servoed:
    # "mean", their mean (the default: the published behaviour on every corner set, noisy
    # ones included), or "polygon", the area centroid of the polygon they span (their convex
    # hull): for any convex prism seen whole its centroid, the grasp error's reference (the
    # kite's four corners: 0.9-1.2 mm from their mean). Three corners always fit a circle: a
    # kite seen by three is servoed on their circle's centre, 15-34 mm off its centroid; no
    # rule on the corners alone tells it from a triangle (docs/design.md, Policies).
    grasp_centre: str = field(default="circumcentre", metadata=choices("circumcentre", "mean"))
    circle_residual_px: float = field(default=3.0, metadata=bounds(0.0, 100.0))
    unfitted_centre: str = field(default="mean", metadata=choices("mean", "polygon"))
    # How long, once per episode, to wait for the whole object (see _reach) before servoing
    # whatever centre the corners give: long enough to bring a cut-off view to the centre,
    # short enough that a noisy sensor's spurious corners cost little of the episode.
    partial_view_patience_s: float = field(default=2.0, metadata=bounds(0.0, 60.0))
    # Align: rotate about the cups' axis at constant ω until within tolerance (paper).
    align_speed_rad_s: float = field(default=0.4, metadata=bounds(0.01, 3.0))
    align_tolerance_deg: float = field(default=1.0, metadata=bounds(0.01, 45.0))
    farthest_corner_ratio: float = field(default=0.85, metadata=bounds(0.0, 1.0))
    # Calibrate p_cc from events and the arm's motion (ours; the paper's "alignment
    # uncertainties"): once per episode, centred on p_cc before the first alignment, turn
    # this far about the cups' axis and centre again. The image turns about the image of
    # that axis, so the translation that centres again tells where the object's centre must
    # sit for the cups to land on it, whatever the hand-eye error (half of it, at 180
    # degrees, is the cups' offset from the object); that point replaces the calibrated p_cc
    # for the rest of the episode. 0: off (the paper).
    calibrate_turn_deg: float = field(default=0.0, metadata=bounds(0.0, 180.0))
    # A correction measured before (``ebvs-calibrate`` writes it): servo p_cc + this lateral
    # offset at the object (m, camera frame) from the first step, with no turn. None: none.
    pcc_correction_m: tuple[float, float] | None = field(default=None, metadata=bounds(-0.05, 0.05))
    # Descend along the optical axis open-loop to contact, suction on, lift (paper). Where the
    # observation has the goal block (v1), the descent also centres the cups on the estimated
    # goal at this gain (ours: a learner's descent that starts off centre is then labelled
    # with the correction, not with "keep descending"); 0 keeps the paper's open loop.
    descend_speed_m_s: float = field(default=0.10, metadata=bounds(0.0, 1.0))
    descend_centring_gain_per_s: float = field(default=3.0, metadata=bounds(0.0, 100.0))
    # The descent starts centred within a few mm: an estimate farther off is a close view's
    # false corners (the object no longer fits the view), and is not followed (servo_point
    # "p_cc"; "image_centre" follows the one estimate it made on the optical axis).
    descend_centring_within_m: float = field(default=0.008, metadata=bounds(0.0, 1.0))
    approach_height_m: float = field(default=0.04, metadata=bounds(0.0, 1.0))  # above nominal top
    approach_speed_m_s: float = field(default=0.03, metadata=bounds(0.0, 1.0))
    contact_speed_m_s: float = field(default=0.01, metadata=bounds(0.0, 1.0))
    lift_speed_m_s: float = field(default=0.08, metadata=bounds(0.0, 1.0))
    # Pick and place (ours; the paper relocates the object without saying how): lift this far
    # above where the cups attached, carry planar at that height onto the target (the target
    # block: V = gain x offset, saturated) until within the tolerance, then lower: fast while
    # the object's bottom (the cups' height less their height at the grasp, which is the
    # object's) is above place_approach_height_m, at the approach speed down to
    # place_contact_height_m, then at the contact speed, centring on the target, until the
    # object touches the table: the cups back at their grasp height, or stalled (they moved
    # less than place_stall_fraction of the commanded contact speed in a step). Then release
    # (suction off) and rise at the lift speed back to the carry height.
    carry_height_m: float = field(default=0.10, metadata=bounds(0.0, 0.5))
    carry_speed_m_s: float = field(default=0.15, metadata=bounds(0.001, 1.0))
    carry_gain_per_s: float = field(default=3.0, metadata=bounds(0.0, 100.0))
    carry_tolerance_m: float = field(default=0.001, metadata=bounds(0.0001, 0.1))
    place_approach_height_m: float = field(default=0.03, metadata=bounds(0.0, 0.5))
    place_contact_height_m: float = field(default=0.008, metadata=bounds(0.0, 0.5))
    place_stall_fraction: float = field(default=0.25, metadata=bounds(0.0, 1.0))

    @classmethod
    def from_yaml(cls, path: str | os.PathLike) -> EBVSPolicyConfig:
        """From a YAML file of these keys, or the name of one shipped in the package
        (``fast``, ``exact_pixels``: `ebvs_gym.configs.shipped_names`); a file that exists wins.

        Raises:
            ConfigError: neither a file nor a shipped name, an unknown key, a bad value.
        """
        return super().from_yaml(config_path("policy", path))


@dataclass
class _EpisodeState:
    """One env's phase-machine state."""

    phase: Phase = Phase.EXPLORE
    waypoints: list[np.ndarray] = field(default_factory=list)  # of the explore sweep (m, world)
    lost_s: float = 0.0
    sweep_on_s: float = 0.0  # how long the sweep goes on before the next reach (lost)
    reach_twist: np.ndarray = field(default_factory=lambda: np.zeros(6))  # REACH's last
    centred_steps: int = 0
    partial_s: float = 0.0  # time spent waiting for the whole object in view
    aligned: bool = False
    yaw_goal: float | None = None  # camera yaw to reach in ALIGN or CALIBRATE (world, rad)
    # Centred on p_cc before CALIBRATE's turn: the cups' position (m, world) and the yaw.
    calibration_start: tuple[np.ndarray, float] | None = None
    last_yaw: float = 0.0  # CALIBRATE's yaw a step ago, and how long the turn has stalled
    stalled_s: float = 0.0
    # The measured p_cc minus the calibrated one, as a lateral offset at the object (m,
    # camera frame): scaled to pixels at each depth. None: not calibrated.
    correction_m: np.ndarray | None = None
    # Pick and place: the cups' height when they attached (the object's height, m) and a
    # step ago in PLACE's contact zone (None: not there yet).
    attach_height_m: float | None = None
    last_height_m: float | None = None
    # servo_point "image_centre": the goal estimate the descent started from (m, world).
    descent_goal_xy: np.ndarray | None = None


class EBVSPolicy:
    """The scripted EBVS controller; `predict` has Stable-Baselines3's signature.

    For an env, `from_env` builds it with everything the env knows::

        policy = EBVSPolicy.from_env(env)
        action, _ = policy.predict(obs)

    Args:
        observation_space: the env's space ("features" Box or "dict" with a "features" key).
        action_space: the env's action space (free axes plus suction).
        config: gains and speeds.
        geometry: camera intrinsics, cup offset, workspace, the twist's reference and the
            control period; by default v0's nominal scene's (a v1 env's differ: `from_env`).
        layout: the features' layout (``env.unwrapped.layout``); by default v0's for the
            space's size.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        config: EBVSPolicyConfig | None = None,
        geometry: ServoGeometry | None = None,
        layout: FeatureLayout | None = None,
    ):
        if isinstance(observation_space, spaces.Dict):
            if "features" not in observation_space.spaces:
                raise ValueError(
                    "EBVSPolicy needs the 'features' observation (obs_mode 'features' or 'dict')"
                )
            feature_space = observation_space["features"]
        elif isinstance(observation_space, spaces.Box) and observation_space.dtype == np.float32:
            feature_space = observation_space
        else:
            raise ValueError(
                f"EBVSPolicy needs obs_mode 'features' or 'dict', got a space {observation_space}"
            )
        self.observation_space = observation_space
        self.action_space = action_space
        self.config = config or EBVSPolicyConfig()
        self.geometry = geometry or ServoGeometry.nominal()
        size = feature_space.shape[0]
        self.layout = layout or FeatureLayout((size - FeatureLayout(0).size) // 3)
        if self.layout.size != size:
            # A v1 space (the goal, motion and search blocks too) is never a v0 layout's size.
            wrong = (
                f"do not match the layout {self.layout}"
                if layout is not None
                else "fit no v0 layout (a v1 env's carry the goal, motion and search blocks too)"
            )
            raise ValueError(
                f"features of size {size} {wrong}: for an env, use EBVSPolicy.from_env(env), "
                "which takes the layout, the geometry and its config from the env"
            )
        if action_space.shape != (len(self.geometry.free_axes) + 1,):
            raise ValueError(
                f"action space {action_space.shape} does not match the free axes "
                f"{self.geometry.free_axes} plus suction"
            )
        if self.config.servo_point == "image_centre":
            self._check_look_then_move()
        self._sweep = SweepPlan(*self.geometry.explore_region, self.config.sweep_past_border_m)
        self._states: list[_EpisodeState] = []

    def _check_look_then_move(self) -> None:
        """Raise ValueError where ``servo_point="image_centre"`` meets settings it cannot use."""
        cfg = self.config
        if not self.layout.goal:
            raise ValueError(
                "servo_point 'image_centre' descends onto the goal estimate, which only v1's "
                "features carry (their goal block): use a v1 env"
            )
        if cfg.calibrate_turn_deg > 0 or cfg.pcc_correction_m is not None:
            raise ValueError(
                "servo_point 'image_centre' does not servo p_cc, so p_cc's calibration "
                "(calibrate_turn_deg, pcc_correction_m) has no use with it"
            )

    @classmethod
    def from_env(cls, env: gym.Env, config: EBVSPolicyConfig | None = None) -> EBVSPolicy:
        """The controller for ``env`` (any EBVS id, v0 or v1, wrapped or not), as ``ebvs-eval
        --policy ebvs`` builds it: the features' layout of ``env.unwrapped``, and the geometry
        of its config (the nominal scene's intrinsics and mount with the env's action axes,
        scales, twist reference and control period).

        Args:
            env: an EBVS env in obs mode "features" or "dict".
            config: the controller's gains and speeds; None: the defaults.

        Raises:
            ValueError: an env in another obs mode, or no EBVS env.
        """
        base = env.unwrapped
        obs_mode = getattr(base, "obs_mode", None)
        if obs_mode not in ("features", "dict") or not hasattr(base, "layout"):
            raise ValueError(
                f"EBVSPolicy reads the 'features' observation: make the env with "
                f"obs_mode='features' or 'dict', not {obs_mode!r}"
            )
        geometry = ServoGeometry.nominal(base.config)
        return cls(env.observation_space, env.action_space, config, geometry, base.layout)

    # -- SB3's PolicyPredictor protocol ---------------------------------------------------
    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Actions for a batch of observations (or a single one); state is kept internally."""
        features = observation["features"] if isinstance(observation, dict) else observation
        features = np.asarray(features, dtype=np.float64)
        single = features.ndim == 1
        batch = features[None] if single else features
        if len(self._states) != len(batch):
            self._states = [self._new_episode() for _ in batch]
        if episode_start is not None:
            for i, start in enumerate(np.atleast_1d(episode_start)):
                if start:
                    self._states[i] = self._new_episode()
        actions = np.stack([self._act(self._states[i], f) for i, f in enumerate(batch)])
        actions = actions.astype(np.float32)
        return (actions[0] if single else actions), None

    def reset(self) -> None:
        """Forget every env's phase state."""
        self._states = []

    def _new_episode(self) -> _EpisodeState:
        stored = self.config.pcc_correction_m
        return _EpisodeState(correction_m=None if stored is None else np.array(stored))

    def pcc_correction_m(self, env_index: int = 0) -> np.ndarray | None:
        """The correction of p_cc in use (m at the object, camera frame), None before any."""
        st = self._states[env_index] if self._states else None
        return None if st is None or st.correction_m is None else st.correction_m.copy()

    def phase(self, env_index: int = 0) -> Phase:
        return self._states[env_index].phase if self._states else Phase.EXPLORE

    def explore_target(self, env_index: int = 0) -> np.ndarray | None:
        """Where the explore sweep heads now (m, world), if exploring."""
        st = self._states[env_index] if self._states else None
        return st.waypoints[0] if st and st.phase == Phase.EXPLORE and st.waypoints else None

    # -- the phase machine --------------------------------------------------------------------
    def _act(self, st: _EpisodeState, vector: np.ndarray) -> np.ndarray:
        obs = self.layout.unpack(vector)
        geo, cfg = self.geometry, self.config
        dt = self.geometry.control_period_s
        if st.phase in (Phase.REACH, Phase.ALIGN, Phase.CALIBRATE):
            st.lost_s = 0.0 if obs["centroid_valid"] > 0.5 else st.lost_s + dt
            if st.lost_s > cfg.lost_after_s:  # the paper falls back to detection: explore again
                st.phase, st.aligned, st.centred_steps = Phase.EXPLORE, False, 0
                st.sweep_on_s = cfg.sweep_on_after_loss_s
                if not cfg.resume_sweep:
                    st.waypoints = []
        twist, suction = np.zeros(6), False
        if st.phase == Phase.EXPLORE:
            twist = self._explore(st, obs)
        elif st.phase == Phase.REACH:
            twist = self._reach(st, obs)
        elif st.phase == Phase.ALIGN:
            twist = self._align(st, obs)
        elif st.phase == Phase.CALIBRATE:
            twist = self._calibrate(st, obs)
        elif st.phase == Phase.DESCEND:
            twist, suction = self._descend(st, obs)
        elif st.phase == Phase.LIFT:
            twist, suction = self._lift(st, obs)
        elif st.phase == Phase.CARRY:
            twist, suction = self._carry(st, obs)
        elif st.phase == Phase.PLACE:
            twist, suction = self._place(st, obs)
        else:
            twist, suction = self._release(st, obs)
        if (
            cfg.reach_lowering_speed_m_s
            and st.phase in (Phase.REACH, Phase.ALIGN)
            and geo.cups_height_m(obs) > cfg.reach_lowering_floor_m
        ):
            twist = twist.copy()
            twist[2] += cfg.reach_lowering_speed_m_s  # the camera's z points down
        return geo.action_from(twist, suction)

    # -- pick and place -----------------------------------------------------------------------
    def _lift(self, st: _EpisodeState, obs: dict) -> tuple[np.ndarray, bool]:
        """Rise holding the object; with a place target, carry once at the carry height."""
        cfg = self.config
        lift = np.array([0, 0, -cfg.lift_speed_m_s, 0, 0, 0.0])
        if "target_dx" not in obs:  # Pick: lift until the episode ends
            return lift, True
        if st.attach_height_m is None:
            st.attach_height_m = self.geometry.cups_height_m(obs)
        if self.geometry.cups_height_m(obs) >= st.attach_height_m + cfg.carry_height_m:
            st.phase = Phase.CARRY
            return self._carry(st, obs)
        return lift, True

    def _towards_target(self, obs: dict, speed_m_s: float) -> tuple[np.ndarray, float]:
        """The planar twist onto the target (V = gain x offset, saturated) and the distance."""
        offset = target_offset_m(obs)
        twist = np.zeros(6)
        twist[:2] = saturate(self.config.carry_gain_per_s * offset, speed_m_s)
        return twist, float(np.linalg.norm(offset))

    def _carry(self, st: _EpisodeState, obs: dict) -> tuple[np.ndarray, bool]:
        cfg = self.config
        twist, distance = self._towards_target(obs, cfg.carry_speed_m_s)
        if distance < cfg.carry_tolerance_m:
            st.phase, st.last_height_m = Phase.PLACE, None
            return self._place(st, obs)
        return twist, True

    def _place(self, st: _EpisodeState, obs: dict) -> tuple[np.ndarray, bool]:
        """Lower onto the table, centring on the target, until the object touches it."""
        cfg, dt = self.config, self.geometry.control_period_s
        height = self.geometry.cups_height_m(obs)
        bottom = height - (st.attach_height_m or 0.0)  # the object's bottom over the table
        stalled = (
            st.last_height_m is not None
            and st.last_height_m - height < cfg.place_stall_fraction * cfg.contact_speed_m_s * dt
        )
        if bottom <= 0.0 or stalled:  # touching: let go
            st.phase = Phase.RELEASE
            return self._release(st, obs)
        if bottom > cfg.place_approach_height_m:
            speed = cfg.descend_speed_m_s
        elif bottom > cfg.place_contact_height_m:
            speed = cfg.approach_speed_m_s
        else:
            speed = cfg.contact_speed_m_s
        twist, _ = self._towards_target(obs, cfg.approach_speed_m_s)
        twist[2] = speed
        # The stall test compares steps at the contact speed only.
        st.last_height_m = height if speed == cfg.contact_speed_m_s else None
        return twist, True

    def _release(self, st: _EpisodeState, obs: dict) -> tuple[np.ndarray, bool]:
        """Suction off, rise back to the carry height, then hold."""
        cfg = self.config
        top = (st.attach_height_m or 0.0) + cfg.carry_height_m
        rise = cfg.lift_speed_m_s if self.geometry.cups_height_m(obs) < top else 0.0
        return np.array([0, 0, -rise, 0, 0, 0.0]), False

    def _explore(self, st: _EpisodeState, obs: dict) -> np.ndarray:
        geo, cfg = self.geometry, self.config
        contiguous = obs["contiguity_count"] >= cfg.contiguity_threshold - 1e-6
        sweeping_on = st.sweep_on_s > 1e-9  # (a sum of control periods: no rounding left)
        st.sweep_on_s = max(st.sweep_on_s - geo.control_period_s, 0.0)
        if obs["centroid_valid"] > 0.5 and contiguous and not sweeping_on:
            st.phase, st.lost_s, st.centred_steps = Phase.REACH, 0.0, 0
            return self._reach(st, obs)
        # Evidence is a heat-map peak, not any corner event: a noisy sensor's stray corner
        # events would keep the sweep at the slow speed while nothing is in view.
        evidence = obs["centroid_valid"] > 0.5 and not sweeping_on
        speed = cfg.explore_slow_speed_m_s if evidence else cfg.explore_speed_m_s
        if "search_dx" in obs:  # v1: the env's sweep, the waypoints a learner sees too
            heading = np.array([obs["search_dx"], obs["search_dy"], 0.0])
            return np.append(heading / max(np.linalg.norm(heading), 1e-9) * speed, [0.0] * 3)
        position = geo.camera_xy(obs)  # the view is centred on the camera, not the cups
        if st.waypoints and np.linalg.norm(st.waypoints[0] - position) < cfg.target_reached_m:
            st.waypoints.pop(0)
        if not st.waypoints:  # a new sweep, from where the camera is
            view = geo.view_half_extent_m(geo.object_depth_m(obs))
            st.waypoints = self._sweep.waypoints(position, geo.camera_yaw(obs), view)
        world_velocity = saturate(st.waypoints[0] - position, 1.0)
        world_velocity = world_velocity / max(np.linalg.norm(world_velocity), 1e-9) * speed
        return geo.camera_twist_from_world(world_velocity, obs)

    def _error_px(self, st: _EpisodeState, obs: dict) -> tuple[np.ndarray, np.ndarray, bool]:
        """The object's centre as configured (``grasp_centre``), p_cc (px), and whether the
        corners seen describe the whole object (at least ``min_corners`` of them, and with the
        circumcentre a circle through them).

        With the circumcentre: the circle's centre where one fits the corners; where none
        does, their mean while the episode's wait at the image centre lasts, then
        ``unfitted_centre`` (their mean, or the centroid of their polygon: a non-cyclic
        prism's centroid when all its corners are seen).
        """
        geo, cfg = self.geometry, self.config
        centre = geo.pixels(np.array([obs["centroid_x"], obs["centroid_y"]]), cfg.pixel_origin)
        corners = geo.pixels(obs["corners"][obs["corner_mask"]], self.config.pixel_origin)
        whole = len(corners) >= cfg.min_corners
        if cfg.grasp_centre == "circumcentre":
            fitted = circumcentre(corners, cfg.circle_residual_px)
            waited = st.partial_s >= cfg.partial_view_patience_s
            if fitted is not None:
                centre = fitted
            elif waited and whole and cfg.unfitted_centre == "polygon":
                polygon = polygon_centroid(corners)
                centre = centre if polygon is None else polygon
            whole = whole and fitted is not None
        if cfg.servo_point == "image_centre":
            return centre, geo.center_px.copy(), whole
        desired = geo.pixels(np.array([obs["desired_x"], obs["desired_y"]]), cfg.pixel_origin)
        if st.correction_m is not None:
            desired = desired + st.correction_m * geo.focal_px / geo.object_depth_m(obs)
        return centre, desired, whole

    def _reach(self, st: _EpisodeState, obs: dict) -> np.ndarray:
        geo, cfg = self.geometry, self.config
        if obs["centroid_valid"] < 0.5:
            return st.reach_twist if cfg.coast_while_unseen else np.zeros(6)
        centroid, desired, whole = self._error_px(st, obs)
        # Fewer corners than a polygon has, or corners no circle passes through: part of the
        # object is out of view, a corner is false, or the polygon is not cyclic (the kite),
        # and the centre is not yet known to be the object's.
        # Bring them to the image centre first, where the whole object fits (p_cc sits
        # off-centre and would keep the rest cut off) and perception re-checks its corners;
        # give up waiting after a while: a still camera sees nothing new, and a noisy sensor's
        # spurious corners may never let a circle fit.
        if not whole and st.partial_s < cfg.partial_view_patience_s:
            target = geo.center_px
            st.partial_s += self.geometry.control_period_s
        else:
            target = desired
        depth = geo.object_depth_m(obs)
        twist = ibvs_twist(centroid, target, depth, geo.focal_px, geo.center_px, cfg.gain_per_s)
        twist[:3] = saturate(twist[:3], cfg.reach_speed_m_s)
        centred = target is desired and np.linalg.norm(centroid - desired) < cfg.centred_px
        st.centred_steps = st.centred_steps + 1 if centred else 0
        if st.centred_steps >= cfg.centred_steps:
            st.centred_steps = 0
            if st.aligned:
                st.phase = Phase.DESCEND
            elif st.calibration_start is not None:  # centred again after CALIBRATE's turn
                st.correction_m = self._measured_correction(st, obs)
                st.calibration_start = None
            elif cfg.calibrate_turn_deg > 0 and st.correction_m is None:
                yaw = geo.camera_yaw(obs)
                st.phase, st.calibration_start = Phase.CALIBRATE, (geo.gripper_xy(obs), yaw)
                st.last_yaw, st.stalled_s = yaw, 0.0
                st.yaw_goal = yaw + np.radians(cfg.calibrate_turn_deg)
            else:
                st.phase, st.yaw_goal = Phase.ALIGN, None
            twist = np.zeros(6)
        st.reach_twist = twist
        return twist

    def _align(self, st: _EpisodeState, obs: dict) -> np.ndarray:
        geo = self.geometry
        if st.yaw_goal is None:
            rotation = self._rotation_to_grasp(st, obs)
            st.yaw_goal = geo.camera_yaw(obs) + geo.yaw_change_for(rotation)
        twist = self._turn(st, obs)
        if twist is None:
            st.phase, st.aligned, st.centred_steps = Phase.REACH, True, 0
            return np.zeros(6)
        return twist

    def _calibrate(self, st: _EpisodeState, obs: dict) -> np.ndarray:
        """Turn about the cups' axis, then centre again (REACH, which measures the result).

        The turn ends early where it stalls (the wrist at its joint limit): the measurement
        takes the angle turned, whatever it is.
        """
        yaw, dt = self.geometry.camera_yaw(obs), self.geometry.control_period_s
        moving = abs(wrap_to_period(yaw - st.last_yaw, 2 * np.pi)) > np.radians(0.05)
        st.last_yaw, st.stalled_s = yaw, 0.0 if moving else st.stalled_s + dt
        twist = self._turn(st, obs, one_way=True)
        if twist is None or st.stalled_s > STALLED_AFTER_S:
            st.phase, st.centred_steps = Phase.REACH, 0
            return np.zeros(6)
        return twist

    def _measured_correction(self, st: _EpisodeState, obs: dict) -> np.ndarray:
        """p_cc's correction (m at the object, camera frame) from CALIBRATE's turn.

        A turn by Δψ (world yaw) about an axis parallel to the optical axis turns the image by
        Δψ about the axis' image p, taking the object's centre from the calibrated p_cc d to
        d + R(Δψ)(d - p) - (d - p); centring it again on d translates the camera by t with
        f·t/Z = (R - I)(d - p), so p - d = (I - R)⁻¹ f·t/Z: the correction is (I - R)⁻¹ t.
        """
        geo = self.geometry
        start_xy, start_yaw = st.calibration_start
        moved = geo.camera_twist_from_world(geo.gripper_xy(obs) - start_xy, obs)[:2]
        turned = float(wrap_to_period(geo.camera_yaw(obs) - start_yaw, 2 * np.pi))
        c, s = np.cos(turned), np.sin(turned)
        if abs(turned) < np.radians(10.0):  # too small a turn to tell
            return np.zeros(2)
        return np.linalg.solve(np.eye(2) - np.array([[c, -s], [s, c]]), moved)

    def _turn(self, st: _EpisodeState, obs: dict, one_way: bool = False) -> np.ndarray | None:
        """The twist turning about the cups' axis towards ``st.yaw_goal``, the shorter way or
        (``one_way``) counter-clockwise however far; None once there."""
        geo, cfg = self.geometry, self.config
        tolerance = np.radians(cfg.align_tolerance_deg)
        remaining = st.yaw_goal - geo.camera_yaw(obs)
        if one_way:
            remaining = float(np.mod(remaining + tolerance, 2 * np.pi) - tolerance)
        else:
            remaining = float(wrap_to_period(remaining, 2 * np.pi))
        if abs(remaining) < tolerance:
            return None
        # Turn at constant ω, slowing only in the last control step so as not to overshoot.
        omega = min(cfg.align_speed_rad_s, abs(remaining) / self.geometry.control_period_s)
        wz = geo.camera_wz_for_yaw_rate(np.sign(remaining) * omega)
        twist = np.zeros(6)
        twist[5] = wz
        if geo.reference == "camera":  # about the cups the turn leaves them where they are
            twist[:3] = rotation_compensation(wz, geo.cups_offset_m)
        return twist

    def _rotation_to_grasp(self, st: _EpisodeState, obs: dict) -> float:
        """Camera rotation θ about its z that brings the cup axis onto a far corner (mod π)."""
        geo = self.geometry
        centroid, _, _ = self._error_px(st, obs)
        corners = geo.pixels(obs["corners"][obs["corner_mask"]], self.config.pixel_origin)
        return rotation_to_far_corner(
            corners, centroid, geo.cup_axis_image_angle, self.config.farthest_corner_ratio
        )

    def _descend(self, st: _EpisodeState, obs: dict) -> tuple[np.ndarray, bool]:
        cfg = self.config
        if obs["attached"] > 0.5:
            st.phase = Phase.LIFT
            if "target_dx" in obs:
                st.attach_height_m = self.geometry.cups_height_m(obs)
            return np.array([0, 0, -cfg.lift_speed_m_s, 0, 0, 0.0]), True
        touching = obs["cup1_contact"] > 0.5 or obs["cup2_contact"] > 0.5
        geo = self.geometry
        cups_height = geo.cups_height_m(obs)
        near = cups_height < geo.nominal_object_height_m + cfg.approach_height_m
        speed = (
            cfg.contact_speed_m_s
            if touching
            else cfg.approach_speed_m_s
            if near
            else cfg.descend_speed_m_s
        )
        twist = np.array([0, 0, speed, 0, 0, 0.0])
        offset = goal_offset_m(obs) if "goal_dx" in obs and obs["goal_known"] > 0.5 else None
        frozen = cfg.servo_point == "image_centre"
        if offset is not None and frozen:
            axes, cups_xy = geo.camera_axes_xy(obs), geo.gripper_xy(obs)
            if st.descent_goal_xy is None:  # the estimate made on the optical axis, kept
                st.descent_goal_xy = cups_xy + axes.T @ offset
            offset = axes @ (st.descent_goal_xy - cups_xy)
        elif offset is not None and st.correction_m is not None:  # the goal is about p_cc
            offset = offset - st.correction_m
        if (
            offset is not None
            and not touching
            and (frozen or np.linalg.norm(offset) < cfg.descend_centring_within_m)
        ):
            twist[:2] = saturate(cfg.descend_centring_gain_per_s * offset, cfg.approach_speed_m_s)
        return twist, touching
