"""``ebvs-calibrate``: where the cups really land in the image, from events, once per session.

A hand-eye calibration error puts the sensor beside (or tilted from) where the robot believes
it is, so the calibrated p_cc is off and the grasp with it. The scripted controller can
measure the error itself (``EBVSPolicyConfig.calibrate_turn_deg``): centred on an object, it
turns about the cups' axis, which the arm's kinematics know exactly, and centres again; the
translation that re-centres tells where the turn's fixed point, the image of the cups' axis,
lies. This program runs that routine on a few seeded episodes (each only until it has
measured), and writes a policy YAML with the median correction as ``pcc_correction_m``:
``ebvs-eval --policy ebvs:THAT.yaml`` then servos the corrected p_cc from the first step.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml
from ebvs_gym.configs import config_path
from ebvs_gym.policies import EBVSPolicy
from ebvs_gym.train.agents import SCRIPTED, is_scripted
from ebvs_gym.train.cli import (
    EvaluationError,
    OneLineParser,
    check_output,
    env_config_help,
    non_negative_int,
    policy_help,
    positive_int,
)
from ebvs_gym.train.episodes import open_episode_env
from tqdm.auto import tqdm

import ebvs_gym
from ebvs_gym.sim.shapes import PAPER_SHAPES

__all__ = ["calibrate", "main"]


def calibrate(
    env_id: str,
    config: str | Path | None,
    episodes: int,
    seed: int = 0,
    turn_deg: float = 180.0,
    policy: str = "ebvs",
    progress: bool = True,
) -> list[np.ndarray | None]:
    """The correction each seeded episode measures (m at the object, camera frame).

    Episode i is reset with ``seed + i`` on the paper's shapes in turn and runs until the
    controller (``policy``: ``ebvs`` or ``ebvs:POLICY.yaml``) has measured its correction;
    None for an episode that ended first (the object never centred).

    Raises:
        EvaluationError: a policy other than the scripted controller, a bad env or config.
    """
    if not is_scripted(policy):
        raise EvaluationError(f"--policy {policy}: only the scripted controller calibrates")
    opened: dict[str, tuple[gym.Env, EBVSPolicy]] = {}  # one env per shape, kept open
    measured, bar = [], None
    try:
        for i in range(episodes):
            shape = PAPER_SHAPES[i % len(PAPER_SHAPES)]
            if shape not in opened:
                env, controller = open_episode_env(
                    policy, env_id, shape, config, "features", None, None
                )
                controller.config = controller.config.replace(
                    calibrate_turn_deg=turn_deg, pcc_correction_m=None
                )
                opened[shape] = env, controller
            if bar is None:  # once the first env has opened: a bad argument is one line, no bar
                bar = tqdm(total=episodes, desc="calibrating", disable=not progress)
            measured.append(_measure(*opened[shape], seed + i))
            bar.update()
    finally:
        for env, _ in opened.values():
            env.close()
        if bar is not None:
            bar.close()
    return measured


def _measure(env: gym.Env, controller: EBVSPolicy, seed: int) -> np.ndarray | None:
    """Run one episode until the controller has measured its correction (None: it ended)."""
    obs, _ = env.reset(seed=seed)
    action, _ = controller.predict(obs, episode_start=np.array([True]))
    while controller.pcc_correction_m() is None:
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            return None
        action, _ = controller.predict(obs, episode_start=np.array([False]))
    return controller.pcc_correction_m()


def policy_yaml(policy: str, correction_m: np.ndarray) -> dict[str, Any]:
    """The policy's config (its YAML's keys, for ``ebvs:YAML``) with the correction."""
    given = None if policy == SCRIPTED else config_path("policy", policy.split(":", 1)[1])
    base = {} if given is None else yaml.safe_load(given.read_text())
    base = {k: v for k, v in (base or {}).items() if k != "calibrate_turn_deg"}
    return {**base, "pcc_correction_m": [round(float(v), 6) for v in correction_m]}


def build_parser() -> argparse.ArgumentParser:
    """The ``ebvs-calibrate`` command line."""
    parser = OneLineParser(prog="ebvs-calibrate", description=__doc__.split("\n\n")[0])
    add = parser.add_argument
    add("--env", default=ebvs_gym.ENV_IDS[0], choices=ebvs_gym.ENV_IDS, help="the task")
    add("--config", help=env_config_help("env config (the robot to calibrate)"))
    add(
        "--policy", default="ebvs", help=policy_help("'ebvs' or 'ebvs:POLICY.yaml': the controller")
    )
    add("--episodes", type=positive_int, default=5, help="measurements (seeded episodes)")
    add("--seed", type=non_negative_int, default=100_000, help="episode i: seed + i")
    add("--turn-deg", type=float, default=180.0, help="the turn about the cups' axis")
    add("--out", metavar="YAML", required=True, help="the policy YAML to write")
    add("--overwrite", action="store_true", help="replace an existing --out")
    return parser


def main(argv: list[str] | None = None) -> int:
    """``ebvs-calibrate``: measure, print each measurement, write the policy YAML."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not 10.0 <= args.turn_deg <= 180.0:
        parser.error(f"--turn-deg must lie in [10, 180] degrees, got {args.turn_deg}")
    out = Path(args.out)
    try:
        check_output("--out", out, args.overwrite)
        measured = calibrate(
            args.env, args.config, args.episodes, args.seed, args.turn_deg, args.policy
        )
    except EvaluationError as exc:
        parser.error(str(exc))
    for i, correction in enumerate(measured):
        text = (
            "not measured (the episode ended first)"
            if correction is None
            else (f"{1000 * correction[0]:+.2f} mm, {1000 * correction[1]:+.2f} mm")
        )
        print(f"seed {args.seed + i}: {text}")
    found = np.array([c for c in measured if c is not None])
    if len(found) == 0:
        parser.error("no episode measured a correction: more --episodes, or check --config")
    median = np.median(found, axis=0)
    spread = found.std(axis=0) * 1000
    print(f"median: {1000 * median[0]:+.2f}, {1000 * median[1]:+.2f} mm "
          f"(std {spread[0]:.2f}, {spread[1]:.2f} mm over {len(found)})")  # fmt: skip
    out.parent.mkdir(parents=True, exist_ok=True)
    header = (
        f"# ebvs-calibrate --env {args.env} --config {args.config} --episodes {args.episodes} "
        f"--seed {args.seed} --turn-deg {args.turn_deg:g}\n"
    )
    out.write_text(header + yaml.safe_dump(policy_yaml(args.policy, median), sort_keys=False))
    print(f"policy: ebvs:{out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
