"""Who touches what in a :class:`~studio.sim.world.World`: the arm, the robot's body, the table, the objects.

:class:`Contacts` names the geoms of one compiled world by what a person would call them: an object by its
name, everything outside the robot that is not an object "table", a robot part by its body's name.
"""

from __future__ import annotations

import mujoco
import numpy as np

from studio.exceptions import SceneError
from studio.sim.scene import body_name


def part_words(body: str) -> str:
    """A robot body's name in plain words: ``r_forearm`` -> ``right forearm``."""
    side = {"r_": "right ", "l_": "left "}.get(body[:2], "")
    return side + (body[2:] if side else body).replace("_", " ")


class Contacts:
    """The contacts of one world's ``model``.

    Parameters
    ----------
    model : mujoco.MjModel
    arm_geom, touchable : ndarray of bool (ngeom,)
        The dragged arm's colliding geoms, and the geoms outside the robot.
    objects : sequence of str
        The scene's object names (mocap bodies :func:`studio.sim.scene.body_name`).
    """

    def __init__(
        self, model: mujoco.MjModel, arm_geom: np.ndarray, touchable: np.ndarray, objects: list[str]
    ) -> None:
        self.model, self.arm_geom, self.touchable = model, arm_geom, touchable
        ids = (mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body_name(n)) for n in objects)
        self.objects = {int(b): n for b, n in zip(ids, objects, strict=True)}

    def geom_name(self, geom: int) -> str:
        return mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, int(geom)) or f"geom{int(geom)}"

    def owner(self, geom: int) -> str:
        """The object a geom belongs to, "table" for anything else outside the robot, else its body."""
        body = int(self.model.geom_bodyid[geom])
        if body in self.objects:
            return self.objects[body]
        if self.touchable[geom]:
            return "table"
        return mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_BODY, body) or f"body{body}"

    def check_clear(self, data: mujoco.MjData) -> None:
        """Raise :class:`SceneError` if an object overlaps the robot in ``data``'s last collision pass."""
        m = self.model
        for g1, g2 in data.contact.geom[: data.ncon]:
            for mine, other in ((g1, g2), (g2, g1)):
                if int(m.geom_bodyid[other]) in self.objects and not self.touchable[mine]:
                    raise SceneError(
                        f"position: object {self.objects[int(m.geom_bodyid[other])]!r} overlaps the robot's "
                        f"{part_words(self.owner(mine))} where it stands at first; move it away",
                        field="position",
                    )

    def arm_pairs(self, data: mujoco.MjData) -> list[tuple[int, int]]:
        """The (arm geom, other geom) pairs touching now, with anything but the arm itself."""
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_collision(self.model, data)
        pairs = []
        for g1, g2 in data.contact.geom[: data.ncon]:
            for mine, other in ((g1, g2), (g2, g1)):
                if self.arm_geom[mine] and not self.arm_geom[other]:
                    pairs.append((int(mine), int(other)))
        return pairs

    def touched(self, data: mujoco.MjData) -> tuple[str, ...]:
        """What the arm touches now (:meth:`owner` names, sorted)."""
        return tuple(sorted({self.owner(other) for _, other in self.arm_pairs(data)}))
