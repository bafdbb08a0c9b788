"""Scene objects: validation naming the field, placement on the table, MuJoCo bodies."""

from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from studio.exceptions import NotFound, SceneError
from studio.sim.robot import load_robot
from studio.sim.scene import Scene, SceneObject, add_to_spec, body_name, place


@pytest.fixture(scope="module")
def robot():
    return load_robot("hoap3")


def box(name="box", position=(0.2, -0.15, 0.0), size=(0.12, 0.12, 0.04), kind="box"):
    return SceneObject(name, kind, position, size)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"position": (0.2, np.nan, 0.0)}, "position"),
        ({"position": (0.2, np.inf, 0.0)}, "position"),
        ({"position": (0.2, 0.1)}, "position"),
        ({"size": (0.004, 0.1, 0.1)}, "size"),
        ({"size": (0.1, 0.3, 0.1)}, "size"),
        ({"kind": "cup"}, "kind"),
        ({"name": "a b"}, "name"),
        ({"name": ""}, "name"),
    ],
)
def test_object_validation_names_the_field(kwargs, field):
    with pytest.raises(SceneError) as error:
        box(**kwargs)
    assert error.value.field == field and str(error.value).startswith(f"{field}:")


def test_scene_is_immutable_with_unique_names():
    scene = Scene((box(), box("wall", kind="obstacle")))
    assert scene.names == ("box", "wall") and len(scene) == 2 and "wall" in scene
    moved = scene.moved("box", (0.25, -0.1, 0.0))
    np.testing.assert_allclose(moved["box"].position, (0.25, -0.1, 0.0))
    np.testing.assert_allclose(scene["box"].position, (0.2, -0.15, 0.0))  # unchanged
    assert scene.without("wall").names == ("box",)
    assert scene.with_object(box("dot", kind="dot")).names == ("box", "wall", "dot")
    with pytest.raises(SceneError, match="^name:"):
        Scene((box(), box()))
    with pytest.raises(NotFound):
        scene["cup"]
    with pytest.raises(ValueError):
        scene["box"].position[0] = 1.0


def test_dict_round_trip_and_missing_field():
    scene = Scene((box(), box("v", kind="forbidden", position=(0.3, 0.0, 0.4))))
    again = Scene.from_dict(scene.to_dict())
    assert again == scene and hash(again) == hash(scene)
    assert again != scene.moved("box", (0.21, -0.15, 0.0))
    data = scene.to_dict()
    del data["objects"][0]["size"]
    with pytest.raises(SceneError, match="size"):
        Scene.from_dict(data)
    with pytest.raises(SceneError, match="^schema_version:"):
        Scene.from_dict({"objects": []})


def test_place_snaps_resting_objects_onto_the_table(robot):
    scene = place(
        Scene((box(position=(0.2, -0.15, 0.9)), box("dot", kind="dot", size=(0.03, 0.03, 0.006)))), robot
    )
    assert scene["box"].position[2] == pytest.approx(robot.table_height + 0.02)
    assert scene["dot"].position[2] == pytest.approx(robot.table_height + 0.003)
    volume = place(Scene((box("v", kind="forbidden", position=(0.3, 0.0, 0.45)),)), robot)["v"]
    assert volume.position[2] == pytest.approx(0.45)  # a forbidden volume may float


@pytest.mark.parametrize("position", [(0.6, 0.0, 0.0), (0.2, 0.33, 0.0), (0.05, -0.1, 0.0)])
def test_off_the_table_is_rejected_with_the_reason(robot, position):
    with pytest.raises(SceneError, match=r"^position: object 'box' footprint .* is off the table top"):
        place(Scene((box(position=position),)), robot)


def test_forbidden_volume_below_table_rejected(robot):
    with pytest.raises(SceneError, match="below the table top"):
        place(Scene((box("v", kind="forbidden", position=(0.3, 0.0, 0.1)),)), robot)


def test_overlapping_the_robot_body_is_rejected(robot):
    # A table reaching under the torso: an object there must be refused because of the chest, not the table.
    wide = SimpleNamespace(
        name="hoap3-wide-table",
        scene_file=robot.scene_file,
        home=robot.home,
        arms=robot.arms,
        table_height=robot.table_height,
        table_bounds=((-0.3, 0.48), (-0.35, 0.35)),
    )
    with pytest.raises(SceneError, match=r"overlaps the robot \((waist|chest)\)"):
        place(Scene((box("o", kind="obstacle", position=(-0.02, 0.0, 0.0), size=(0.1, 0.1, 0.1)),)), wide)
    place(Scene((box("o", kind="obstacle", position=(0.2, 0.0, 0.0), size=(0.1, 0.1, 0.1)),)), wide)


def test_objects_become_mocap_bodies(robot):
    scene = place(
        Scene(
            (
                box(),
                box("wall", kind="obstacle", position=(0.3, 0.1, 0.0), size=(0.1, 0.02, 0.08)),
                box("dot", kind="dot", position=(0.3, -0.2, 0.0), size=(0.03, 0.03, 0.006)),
                box("v", kind="forbidden", position=(0.35, 0.0, 0.4)),
            )
        ),
        robot,
    )
    spec = mujoco.MjSpec.from_file(str(robot.scene_file))
    add_to_spec(scene, spec)
    model = spec.compile()
    assert model.nmocap == 4
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)

    def geoms(name):
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body_name(name))
        return np.flatnonzero(model.geom_bodyid == b)

    box_geoms = geoms("box")
    assert len(box_geoms) == 5  # floor + 4 walls: open at the top
    top = data.geom_xpos[box_geoms, 2] + model.geom_size[box_geoms, 2]
    assert top.max() == pytest.approx(robot.table_height + 0.04)
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "object_box_floor")
    assert data.geom_xpos[floor, 2] + model.geom_size[floor, 2] < robot.table_height + 0.01
    assert all(model.geom_contype[g] and model.geom_conaffinity[g] for g in (*box_geoms, *geoms("wall")))
    assert all(
        model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0 for g in (*geoms("dot"), *geoms("v"))
    )
    # Moving an object is a mocap write, no recompilation.
    mocap = model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body_name("wall"))]
    data.mocap_pos[mocap] = (0.25, 0.0, 0.35)
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(data.geom_xpos[geoms("wall")[0]], (0.25, 0.0, 0.35))
