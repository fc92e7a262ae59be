"""The twin suction cups: their contacts with the object and the adhesion they apply.

Suction acts only while both cups touch the object (design): each cup carries a MuJoCo
adhesion actuator; before every physics substep :meth:`SuctionGripper.adhere` sets both
adhesion controls to 1 if suction is on and both cup geoms are in contact with the object (the
contacts of the current state) and neither touches a distractor, and to 0 otherwise. One cup
alone never pulls, and a distractor is never held.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numba import njit

from ebvs_gym.sim.distractors import Distractors, touching_any
from ebvs_gym.sim.model import CUP_NAMES
from ebvs_gym.sim.prism import PrismObject

__all__ = ["SuctionGripper", "contact_geoms"]


def contact_geoms(data: mujoco.MjData) -> np.ndarray:
    """The geom ids (ncon, 2) of the current contacts."""
    return data.contact.geom[: data.ncon].reshape(-1, 2)


@njit(cache=True, nogil=True)
def _touching(pairs: np.ndarray, target: int, left: int, right: int) -> tuple[bool, bool]:
    """Whether a contact of ``pairs`` (n, 2) joins ``target`` with ``left``, with ``right``
    (compiled: the adhesion asks before every physics substep)."""
    with_left = with_right = False
    for k in range(pairs.shape[0]):
        a, b = pairs[k, 0], pairs[k, 1]
        other = b if a == target else (a if b == target else -1)
        with_left |= other == left
        with_right |= other == right
    return with_left, with_right


class SuctionGripper:
    """The cups ``cup_left`` and ``cup_right``, their suction command and adhesion.

    Args:
        model, data: the scene's MuJoCo model and data.
        target: the object the cups hold (its active geom is the one they can touch).
        distractors: the things they must not hold (None: none).

    Attributes:
        geoms: the cups' geom ids (left, right).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        target: PrismObject,
        distractors: Distractors | None = None,
    ) -> None:
        self.data = data
        self._target = target
        self._distractors = distractors
        self._center_site = model.site("cups_center").id
        self._cup_sites = [model.site(f"{name}_site").id for name in CUP_NAMES]
        self.geoms = np.array([model.geom(f"{name}_geom").id for name in CUP_NAMES])
        self._left, self._right = (int(g) for g in self.geoms)
        self._adhesion = np.array(
            [model.actuator(n.replace("cup", "suction")).id for n in CUP_NAMES]
        )
        self._suction = False

    @property
    def suction(self) -> bool:
        """The suction command."""
        return self._suction

    def set_suction(self, on: bool) -> None:
        """Switch the suction command (it acts only while both cups touch the object)."""
        if not isinstance(on, (bool, np.bool_)):
            raise TypeError(f"suction must be a bool, got {on!r}")
        self._suction = bool(on)

    def reset(self) -> None:
        """Suction off, no adhesion."""
        self._suction = False
        self.data.ctrl[self._adhesion] = 0.0

    def adhere(self) -> None:
        """Gate the adhesion on the current contacts (before each physics substep)."""
        self.data.ctrl[self._adhesion] = 1.0 if self.attached() else 0.0

    def contacts(self) -> tuple[bool, bool]:
        """Whether each cup (left, right) touches the object."""
        return _touching(contact_geoms(self.data), self._target.geom_id, self._left, self._right)

    def touches(self) -> tuple[bool, bool]:
        """Whether each cup (left, right) touches the object or a distractor: what a cup's
        contact sensor tells the robot, which cannot tell them apart."""
        left, right = self.contacts()
        if self._distractors is None or not len(self._distractors):
            return left, right
        pairs, others = contact_geoms(self.data), self._distractors.geom_ids
        return (
            left or touching_any(pairs, self.geoms[:1], others),
            right or touching_any(pairs, self.geoms[1:], others),
        )

    def attached(self) -> bool:
        """Suction on, both cups touching the object and neither a distractor (the adhesion
        is acting)."""
        return self._suction and all(self.contacts()) and not self.on_distractor()

    def on_distractor(self) -> bool:
        """Whether a cup touches a placed distractor."""
        if self._distractors is None or not len(self._distractors):
            return False
        return touching_any(contact_geoms(self.data), self.geoms, self._distractors.geom_ids)

    def center(self) -> np.ndarray:
        """Midpoint of the two cup lips (3,), world."""
        return self.data.site_xpos[self._center_site].copy()

    def axis_yaw(self) -> float:
        """Yaw of the line through both cups (rad, wrapped to [-π/2, π/2): a line has no sign)."""
        delta = self.data.site_xpos[self._cup_sites[1]] - self.data.site_xpos[self._cup_sites[0]]
        yaw = math.atan2(delta[1], delta[0])
        return (yaw + math.pi / 2) % math.pi - math.pi / 2
