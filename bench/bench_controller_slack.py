"""Benchmark: where the scripted controller's time to the attach goes, and what overlapping
its phases would gain (issue 23, part 2: a bound on what an agent correcting it could win).

The controller (its defaults, or ``--policy-config``) on seeded ``ebvs_gym/EBVSPick-v1``
episodes, features: the controller's phase at each step until the cups attach, and with
``--lower`` a share of v1's vertical speed limit (in [0, 1]) added to its reach and align while
the cups are above ``--floor`` (m above the table; the controller's own
``reach_lowering_speed_m_s`` and ``reach_lowering_floor_m``): the descent started while it
still reaches. Prints one line per episode (success, time to the attach, e_grasp, steps per
phase) and the means: success, e_grasp, time to the attach (``ebvs-eval``'s time to grasp is
this and the lift), seconds per phase; then what of e_grasp a correction could remove: the
cups' offset from the top face's centre at the attach in the camera frame, its mean over the
episodes and its least-squares line in the object's height offset from the nominal one (the
controller's p_cc assumes the nominal height), and the mean e_grasp left once each is taken
off. Last, what perception's corners tell of that height, per episode against the true one:
from their expansion, the top's height that makes their circumradius times the depth most
nearly constant over the descent (the top face is parallel to the image, so its image scales
as 1/Z exactly); from parallax, the height at which the rays through their circle's centre
from every view before the attach (the calibrated camera's pose from the arm) meet most
nearly in one point.

``--true-depth`` (a bound, not an agent: privileged) gives the env the object's true height
in place of the nominal one from the reset on: p_cc, the goal estimate and perception's
motion hint at the true depth. ``--look-then-move`` (a strategy the depth does not enter, no
privilege) sets the controller's ``servo_point`` to ``"image_centre"``: it servos the object
onto the image centre instead of p_cc, and descends onto the goal estimate made there::

    MUJOCO_GL=egl python bench/bench_controller_slack.py [--episodes 20] [--seed 0] \\
        [--lower 1.0 --floor 0.30] [--policy-config SETTINGS.yaml] \\
        [--true-depth | --look-then-move]
"""

from __future__ import annotations

import argparse
from collections import Counter
from dataclasses import dataclass, field, replace

import ebvs_gym  # noqa: F401  (sets MUJOCO_GL=egl when unset, before mujoco is imported)

# isort: split
import gymnasium as gym
import numpy as np
from common import machine_line
from ebvs_gym.policies import EBVSPolicy, EBVSPolicyConfig, Phase

from ebvs_gym.envs.estimate import CIRCLE_RESIDUAL_PX  # the goal estimate's circle test
from ebvs_gym.perception.polygon import circumcentre

SHAPES = ("triangle", "rectangle", "pentagon")
TOP_SEARCH_M = 0.03  # the fits look for the top this far about the nominal height
MIN_SAMPLES = 5  # a fit needs this many views


@dataclass
class Episode:
    """One episode: success, time to the attach (s; None: no attach), the grasp row at it
    (`grasp_row`), the steps in each phase before it, the object top's height at the reset
    (m), and wherever the corners fit a circle before the attach, the descent's (camera height
    m, circumradius px) and every view's (optical centre, the ray through the circle's centre,
    world)."""

    top_m: float
    success: bool = False
    attach_s: float | None = None
    grasp: np.ndarray | None = None
    phases: Counter = field(default_factory=Counter)
    descent: list[tuple[float, float]] = field(default_factory=list)
    views: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)


def run_episode(
    env: gym.Env,
    policy: EBVSPolicy,
    seed: int,
    true_depth: bool = False,
) -> Episode:
    """One episode of ``policy`` (with ``true_depth`` the env's depth the object's true one)."""
    unwrapped = env.unwrapped
    obs, _ = env.reset(seed=seed)
    scene, period = unwrapped.scene, unwrapped.config.control_period_s
    episode, info = Episode(top_m=float(scene.object.top_center()[2])), {}
    if true_depth:  # the same scene again (the seed draws it), at the true depth from the start
        unwrapped._nominal_height_m = episode.top_m
        obs, _ = env.reset(seed=seed)
    for step in range(env.spec.max_episode_steps):
        action, _ = policy.predict(obs)
        if episode.attach_s is None:
            episode.phases[policy.phase().name] += 1
        obs, _, terminated, truncated, info = env.step(action)
        corners = unwrapped.perception.corners
        attached = episode.attach_s is not None
        centre = None if attached else circumcentre(corners, CIRCLE_RESIDUAL_PX)
        if centre is not None:
            rotation, optical_centre = scene.camera_pose()
            f, cx, cy = scene.intrinsics
            ray = rotation @ np.array([(centre[0] - cx) / f, (centre[1] - cy) / f, 1.0])
            episode.views.append((optical_centre, ray))
            if policy.phase() == Phase.DESCEND:
                radius = float(np.linalg.norm(corners - centre, axis=1).mean())
                episode.descent.append((scene.camera_height_m(), radius))
        if episode.attach_s is None and "grasp_error_mm" in info:
            episode.attach_s = step * period
            episode.grasp = grasp_row(env, float(info["grasp_error_mm"]))
        if terminated or truncated:
            break
    episode.success = bool(info.get("is_success"))
    return episode


def candidate_tops(nominal_m: float) -> np.ndarray:
    """The top heights (m) the fits try: every 0.1 mm within ``TOP_SEARCH_M`` of nominal."""
    return nominal_m + np.linspace(-TOP_SEARCH_M, TOP_SEARCH_M, 601)


def top_from_expansion(descent: list[tuple[float, float]], nominal_m: float) -> float | None:
    """The top's height (m) that makes radius x (camera height - top) most nearly constant
    (least median deviation of its log, outliers ignored) over the descent; None with fewer
    than ``MIN_SAMPLES`` samples."""
    if len(descent) < MIN_SAMPLES:
        return None
    heights, radii = np.array(descent).T
    tops = candidate_tops(nominal_m)
    logs = np.log(radii) + np.log(np.maximum(heights[None] - tops[:, None], 1e-6))
    spread = np.median(np.abs(logs - np.median(logs, axis=1, keepdims=True)), axis=1)
    return float(tops[np.argmin(spread)])


def top_from_parallax(views: list[tuple[np.ndarray, np.ndarray]], nominal_m: float) -> float | None:
    """The top's height (m) at which the views' rays meet the plane of that height most nearly
    in one point (least median distance from the points' median); None with fewer than
    ``MIN_SAMPLES`` views."""
    if len(views) < MIN_SAMPLES:
        return None
    origins, rays = (np.array(a) for a in zip(*views, strict=True))
    tops = candidate_tops(nominal_m)
    reach = (tops[:, None] - origins[None, :, 2]) / rays[None, :, 2]  # (tops, views)
    points = origins[None, :, :2] + reach[..., None] * rays[None, :, :2]
    centre = np.median(points, axis=1, keepdims=True)
    spread = np.median(np.linalg.norm(points - centre, axis=2), axis=1)
    return float(tops[np.argmin(spread)])


def height_fit_line(name: str, fits: list[tuple[float, float]]) -> str:
    """A fit's errors (fitted minus true top, m) against the heights' spread (true minus
    nominal, m), over the episodes it fitted."""
    error, offset = 1000.0 * np.array(fits).reshape(-1, 2).T
    return (
        f"  the top's height from the corners' {name} ({len(fits)} episodes): error median "
        f"|{np.median(np.abs(error)):.1f}| mm, mean {error.mean():.1f}, std {error.std():.1f} "
        f"mm; the heights' own std about the nominal {offset.std():.1f} mm"
    )


def grasp_row(env: gym.Env, error_mm: float) -> np.ndarray:
    """(e_grasp, the cups' offset from the top face's centre along the camera's x and y, the
    object's height offset from the nominal one), all in mm."""
    unwrapped = env.unwrapped
    scene = unwrapped.scene
    offset = np.zeros(3)
    offset[:2] = scene.gripper.center()[:2] - scene.object.top_center()[:2]
    rotation, _ = scene.sensor_pose()
    height = scene.object.top_center()[2] - unwrapped.config.task.nominal_height_m
    return np.array([error_mm, *(1000.0 * rotation.T @ offset)[:2], 1000.0 * height])


def correctable(rows: np.ndarray) -> str:
    """What of the mean e_grasp a correction of the cups' offset would remove (`grasp_row`s)."""
    error, offset, height = rows[:, 0], rows[:, 1:3], rows[:, 3]
    bias = offset.mean(axis=0)
    design = np.column_stack([np.ones_like(height), height])
    line, *_ = np.linalg.lstsq(design, offset, rcond=None)
    left = np.linalg.norm(offset - design @ line, axis=1).mean()
    return (
        f"  e_grasp {error.mean():.2f} mm; the offset's mean (camera x, y) {bias.round(2)} mm, "
        f"{np.linalg.norm(offset - bias, axis=1).mean():.2f} mm left without it; its slope in "
        f"the height offset {line[1].round(3)} mm/mm (height offsets {height.min():.1f} to "
        f"{height.max():.1f} mm), {left:.2f} mm left without both"
    )


def controller_settings(args: argparse.Namespace, env: gym.Env) -> EBVSPolicyConfig:
    """The controller's settings: ``--policy-config``'s (or the defaults), lowering while it
    reaches at ``--lower`` of ``env``'s vertical limit, looking then moving."""
    config = (
        EBVSPolicyConfig.from_yaml(args.policy_config) if args.policy_config else EBVSPolicyConfig()
    )
    if args.lower:
        config = replace(
            config,
            reach_lowering_speed_m_s=args.lower * env.unwrapped.config.action.max_axial_speed_m_s,
            reach_lowering_floor_m=args.floor,
        )
    if args.look_then_move:
        config = replace(config, servo_point="image_centre")
    return config


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20, help="episodes per shape")
    parser.add_argument("--seed", type=int, default=0, help="episode i has seed + i")
    parser.add_argument("--lower", type=float, default=0.0, help="vz added in reach and align")
    parser.add_argument("--floor", type=float, default=0.30, help="cups' height (m) it stops at")
    parser.add_argument("--policy-config", default=None, help="the controller's settings (YAML)")
    depth = parser.add_mutually_exclusive_group()
    depth.add_argument("--true-depth", action="store_true", help="the object's true height")
    depth.add_argument("--look-then-move", action="store_true", help="servo_point image_centre")
    args = parser.parse_args()
    if not 0.0 <= args.lower <= 1.0:
        parser.error(f"--lower must lie in [0, 1] (a share of v1's vz limit), not {args.lower}")
    print(machine_line())
    successes, times, grasps, phases = 0, [], [], Counter()
    fits: dict[str, list[tuple[float, float]]] = {"expansion in the descent": [], "parallax": []}
    for shape in SHAPES:
        env = gym.make("ebvs_gym/EBVSPick-v1", shape=shape, obs_mode="features")
        period = env.unwrapped.config.control_period_s
        nominal = env.unwrapped.config.task.nominal_height_m
        config = controller_settings(args, env)
        for i in range(args.episodes):
            policy = EBVSPolicy.from_env(env, config)  # a fresh controller per episode
            ep = run_episode(env, policy, args.seed + i, args.true_depth)
            successes += ep.success
            phases.update(ep.phases)
            if ep.attach_s is not None:
                times.append(ep.attach_s)
                grasps.append(ep.grasp)
            tops = top_from_expansion(ep.descent, nominal), top_from_parallax(ep.views, nominal)
            for found, fitted in zip(tops, fits.values(), strict=True):
                if found is not None:
                    fitted.append((found - ep.top_m, ep.top_m - nominal))
            per_phase = " ".join(f"{name.lower()} {n}" for name, n in ep.phases.items())
            attach = "none" if ep.attach_s is None else f"{ep.attach_s:.1f} s"
            error = "-" if ep.grasp is None else f"{ep.grasp[0]:.1f} mm"
            print(f"{shape} {args.seed + i}: success {ep.success}, attach {attach}, e_grasp "
                  f"{error}, steps: {per_phase}", flush=True)  # fmt: skip
        env.close()
    n, grasps = len(SHAPES) * args.episodes, np.array(grasps).reshape(-1, 4)  # none: (0, 4)
    seconds = ", ".join(f"{name.lower()} {k * period / n:.1f}" for name, k in phases.items())
    depth = "true" if args.true_depth else "nominal"
    depth += ", look then move" if args.look_then_move else ""
    print(f"lower {args.lower} above {args.floor} m, settings {args.policy_config or 'defaults'}, "
          f"{depth} depth:")  # fmt: skip
    print(f"  success {successes}/{n}, mean e_grasp {grasps[:, 0].mean():.2f} mm, mean time to "
          f"the attach {np.mean(times):.2f} s; s per phase before it: {seconds}")  # fmt: skip
    if len(grasps) > 2:  # a line in the height offset needs three attaches
        print(correctable(grasps))
    for name, fitted in fits.items():
        if fitted:
            print(height_fit_line(name, fitted))


if __name__ == "__main__":
    main()
