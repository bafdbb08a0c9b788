"""robots/*: the visual shells are drawing only (no mass, no contacts), and they give each robot its size.

The shells (visual geoms, class ``visual``: group 2, contype/conaffinity 0, density 0) may change freely;
the physics may not: the colliding geoms, every body's mass and inertia (MuJoCo and Pinocchio) are those of
the ``<inertial>`` elements and the collision geoms the models had before the shells were drawn.
"""

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from studio.sim.robot import ROBOTS, load_robot

_PARTS = {"chest", "head", "l_upper_arm", "r_upper_arm", "l_forearm", "r_forearm", "l_hand", "r_hand"}
COLLIDING = {"hoap3": _PARTS | {"waist"}, "hoap2": _PARTS | {"waist"}, "robota2": _PARTS | {"pelvis"}}
"""The geoms that collide, ``<part>_collision``, as before the shells."""
TOTAL_MASS = {"hoap3": 5.908, "hoap2": 4.628, "robota2": 3.93}
"""Robot-file mass [kg] before the shells (robots.md's masses; Robota II's estimates)."""
HEIGHT = {"hoap3": (0.58, 0.62), "hoap2": (0.48, 0.52), "robota2": (0.55, 0.62)}
"""Top of the head at the home pose [m]: HOAP-3 about 60 cm, HOAP-2 50 cm (robots.md); Robota II's is set
by its estimated neck height (0.47 m), which the kinematics use."""


def _robot_model(name: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(load_robot(name).robot_file))


def _inertials(name: str) -> dict[str, tuple[str | None, float, np.ndarray]]:
    """Each body's joint (None for the root), ``<inertial>`` mass and inertia matrix, read from the file."""
    out = {}
    for body in ET.parse(load_robot(name).robot_file).getroot().iter("body"):
        inertial, joint = body.find("inertial"), body.find("joint")
        xx, yy, zz, xy, xz, yz = (float(v) for v in inertial.get("fullinertia").split())
        matrix = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        out[body.get("name")] = (
            None if joint is None else joint.get("name"),
            float(inertial.get("mass")),
            matrix,
        )
    return out


def _top(model: mujoco.MjModel, data: mujoco.MjData, g: int) -> float:
    """Highest point of geom ``g`` in the world [m] (exact for the primitive shapes the shells use)."""
    r, size, kind = data.geom_xmat[g].reshape(3, 3)[2], model.geom_size[g], model.geom_type[g]
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        reach = size[0]
    elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        reach = np.linalg.norm(r * size)
    elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        reach = abs(r[2]) * size[1] + size[0]
    elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        reach = abs(r[2]) * size[1] + size[0] * np.sqrt(max(0.0, 1.0 - r[2] ** 2))
    else:  # box
        reach = np.abs(r) @ size
    return float(data.geom_xpos[g][2] + reach)


@pytest.mark.parametrize("name", ROBOTS)
def test_only_the_collision_geoms_collide_and_the_shells_weigh_nothing(name):
    model = _robot_model(name)
    colliding = {
        model.geom(g).name for g in range(model.ngeom) if model.geom_contype[g] or model.geom_conaffinity[g]
    }
    assert colliding == {f"{part}_collision" for part in COLLIDING[name]}
    shells = [g for g in range(model.ngeom) if model.geom_group[g] == 2]
    assert len(shells) > len(colliding)  # rounded shells, more parts than the simple collision shapes
    assert all(model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0 for g in shells)
    assert {model.geom_group[g] for g in range(model.ngeom)} == {2, 3}
    assert model.body_mass.sum() == pytest.approx(TOTAL_MASS[name], abs=1e-9)


@pytest.mark.parametrize("name", ROBOTS)
def test_mujoco_and_pinocchio_masses_and_inertias_are_the_files_inertials(name):
    model, robot = _robot_model(name), load_robot(name)
    pin_model = robot.pin_model
    for body, (joint, mass, inertia) in _inertials(name).items():
        b = model.body(body).id
        assert model.body_mass[b] == pytest.approx(mass, abs=1e-12)
        np.testing.assert_allclose(np.sort(model.body_inertia[b]), np.linalg.eigvalsh(inertia), atol=1e-12)
        if joint is not None:  # the jointless root is folded into Pinocchio's universe
            link = pin_model.inertias[pin_model.getJointId(joint)]
            assert link.mass == pytest.approx(mass, abs=1e-12)
            np.testing.assert_allclose(link.inertia, inertia, atol=1e-12)


@pytest.mark.parametrize("name", ROBOTS)
def test_the_shells_give_the_robot_its_height_and_reach_the_floor(name):
    robot = load_robot(name)
    model = _robot_model(name)
    data = mujoco.MjData(model)
    data.qpos[:] = robot.home
    mujoco.mj_kinematics(model, data)
    shells = [g for g in range(model.ngeom) if model.geom_group[g] == 2]
    low, high = HEIGHT[name]
    assert low <= max(_top(model, data, g) for g in shells) <= high
    assert min(data.geom_xpos[g][2] - model.geom_rbound[g] for g in shells) < 0.01  # legs to the floor
    head = model.body("head").id
    assert max(_top(model, data, g) for g in shells if model.geom_bodyid[g] == head) == pytest.approx(
        max(_top(model, data, g) for g in shells), abs=1e-9
    )  # the head is the top
