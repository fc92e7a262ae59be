"""EBVSReach-v0: servo the cups over the object's centre, aligned, and hold."""

from __future__ import annotations

from ebvs_gym.envs.base import EBVSEnv
from ebvs_gym.envs.task import ReachTask

__all__ = ["EBVSReachEnv"]


class EBVSReachEnv(EBVSEnv):
    """
    ## Description

    The first half of `EBVSPick-v0` as a task of its own, easier to learn: find the prism and
    hold the cups' centre over its top-face centre with the cup axis along a grasp direction.
    Scene, sensor and perception are those of `EBVSPickEnv` (see its manual).

    ## Action Space

    As `EBVSPickEnv`: `Box(-1, 1, (5,), float32)`, (vx, vy, vz, wz, suction), scaled by
    0.15 m/s, 0.15 m/s, 0.1 m/s, 0.6 rad/s; suction has no use here.

    ## Observation Space

    As `EBVSPickEnv` (`obs_mode` "surfaces", "features", "dict" or "state").

    ## Rewards

    Dense: `distance` (-|cups' centre - top-face centre| in the table plane / 0.1 m),
    `alignment` (-0.3 x angle to the nearest grasp direction / 45 deg), `success` (+10),
    `failure` (-5). Sparse: 1 on success.

    ## Starting State

    As `EBVSPickEnv`.

    ## Episode End

    Terminates on success: the cups' centre within 5 mm of the top-face centre (table plane)
    and the cup axis within 5 deg of a grasp direction (modulo the shape's symmetry), held
    for 0.5 s; or on failure as in `EBVSPickEnv`. Truncates after 750 steps (15 s).

    ## Info

    As `EBVSPickEnv`.

    ## Arguments

    As `EBVSPickEnv`.

    ## Version History

    - v0: initial release.
    """

    task_class = ReachTask
