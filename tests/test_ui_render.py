"""Drawing MuJoCo models and learning overlays in viser (studio/ui/render.py)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np
import pytest
import viser
import viser.transforms as vtf
from ui_client import FakeBrowser

from studio.ui import overlays, render

HOAP3 = Path(__file__).resolve().parent.parent / "robots" / "hoap3" / "scene.xml"


@pytest.fixture(scope="module")
def server() -> Iterator[viser.ViserServer]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


@pytest.fixture(scope="module")
def hoap3() -> mujoco.MjModel:
    if not HOAP3.exists():
        pytest.skip("robots/hoap3/scene.xml is not there yet")
    from studio.sim.robot import load_robot

    return load_robot("hoap3").mj_model


def _world_pose(frame: viser.FrameHandle, node: viser.SceneNodeHandle) -> vtf.SE3:
    parent = vtf.SE3.from_rotation_and_translation(
        vtf.SO3(np.asarray(frame.wxyz)), np.asarray(frame.position)
    )
    child = vtf.SE3.from_rotation_and_translation(vtf.SO3(np.asarray(node.wxyz)), np.asarray(node.position))
    return parent @ child


def test_robot_view_draws_one_node_per_visual_geom(server: viser.ViserServer, hoap3: mujoco.MjModel) -> None:
    with FakeBrowser.connect(f"ws://127.0.0.1:{server.get_port()}") as browser:
        view = render.RobotView(server, hoap3, root="/hoap3")
        visual = render.visual_geoms(hoap3)
        assert len(view.frames) == hoap3.nbody
        assert sorted(view.geoms) == visual
        assert all(hoap3.geom_group[g] < 3 for g in visual)  # collision-only group 3 skipped
        assert len(visual) == int(np.sum(hoap3.geom_group < 3))
        last = f"/hoap3/body{hoap3.geom_bodyid[visual[-1]]}/geom{visual[-1]}"
        browser.wait_for(lambda m: m.get("name") == last)
        drawn = {
            m["name"] for m in browser.messages if m.get("name", "").startswith("/hoap3/") and "props" in m
        }
        assert {name for name in drawn if "/geom" in name} == {
            f"/hoap3/body{hoap3.geom_bodyid[g]}/geom{g}" for g in visual
        }
        view.remove()


def test_update_moves_the_frames_to_the_simulated_pose(
    server: viser.ViserServer, hoap3: mujoco.MjModel
) -> None:
    view = render.RobotView(server, hoap3, root="/hoap3_update")
    data = mujoco.MjData(hoap3)
    hinges = hoap3.jnt_qposadr[hoap3.jnt_type == mujoco.mjtJoint.mjJNT_HINGE]
    data.qpos[hinges] += np.random.default_rng(0).uniform(-0.5, 0.5, len(hinges))
    mujoco.mj_kinematics(hoap3, data)
    view.update(data.xpos, data.xquat)
    for b, frame in enumerate(view.frames):
        np.testing.assert_allclose(frame.position, data.xpos[b], atol=1e-12)
        np.testing.assert_allclose(frame.wxyz, data.xquat[b], atol=1e-12)
    for g, node in view.geoms.items():  # each geom lands where MuJoCo puts it
        pose = _world_pose(view.frames[hoap3.geom_bodyid[g]], node)
        np.testing.assert_allclose(pose.translation(), data.geom_xpos[g], atol=1e-9)
        np.testing.assert_allclose(pose.rotation().as_matrix(), data.geom_xmat[g].reshape(3, 3), atol=1e-9)
    with pytest.raises(ValueError, match="xpos, xquat"):
        view.update(data.xpos[:-1], data.xquat)
    view.remove()


def test_update_poses_takes_named_bodies(server: viser.ViserServer, hoap3: mujoco.MjModel) -> None:
    view = render.RobotView(server, hoap3, root="/hoap3_named")
    name, b = next(iter((n, b) for n, b in view.body_ids.items() if b > 0))
    view.update_poses(
        {name: ((0.1, 0.2, 0.3), (0.0, 1.0, 0.0, 0.0)), "no_such_body": ((0, 0, 0), (1, 0, 0, 0))}
    )
    np.testing.assert_allclose(view.frames[b].position, (0.1, 0.2, 0.3))
    np.testing.assert_allclose(view.frames[b].wxyz, (0.0, 1.0, 0.0, 0.0))
    view.remove()


def test_every_primitive_and_material_colour(server: viser.ViserServer) -> None:
    xml = """<mujoco><asset><material name="red" rgba="1 0 0 1"/></asset><worldbody>
      <geom type="plane" size="0 0 0.1"/>
      <body name="a" pos="0 0 1"><freejoint/>
        <geom type="box" size="0.1 0.2 0.3" material="red"/><geom type="sphere" size="0.1" rgba="0 1 0 0.5"/>
        <geom type="capsule" size="0.05 0.2"/><geom type="cylinder" size="0.05 0.2"/>
        <geom type="ellipsoid" size="0.1 0.2 0.3"/><geom type="box" size="0.1 0.1 0.1" group="3"/>
      </body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    view = render.RobotView(server, model, root="/primitives")
    assert sorted(view.geoms) == [0, 1, 2, 3, 4, 5]  # the group-3 box is collision-only
    np.testing.assert_allclose(view.geoms[1].dimensions, (0.2, 0.4, 0.6))
    assert view.geoms[1].color == (255, 0, 0)  # from the material
    assert view.geoms[2].opacity == pytest.approx(0.5)
    np.testing.assert_allclose(view.geoms[5].scale, (0.1, 0.2, 0.3))
    view.remove()


def test_capsule_and_tube_meshes_have_the_right_shape() -> None:
    vertices, faces = render.capsule_mesh(radius=0.05, half_length=0.2)
    axis = np.clip(vertices[:, 2], -0.2, 0.2)
    distance = np.linalg.norm(vertices - np.stack([0 * axis, 0 * axis, axis], -1), axis=1)
    np.testing.assert_allclose(distance, 0.05, atol=1e-6)
    assert vertices[:, 2].max() == pytest.approx(0.25) and faces.max() < len(vertices)
    path = np.stack([np.linspace(0, 1, 20), np.sin(np.linspace(0, 3, 20)), np.zeros(20)], -1)
    radii = np.linspace(0.01, 0.03, 20)
    vertices, faces = render.tube_mesh(path, radii, segments=8)
    rings = vertices.reshape(20, 8, 3)
    np.testing.assert_allclose(
        np.linalg.norm(rings - path[:, None], axis=2), radii[:, None].repeat(8, 1), atol=1e-6
    )
    assert faces.shape == (19 * 8 * 2, 3) and faces.max() == len(vertices) - 1


def test_ellipsoids_reproduce_the_covariances(server: viser.ViserServer) -> None:
    rng = np.random.default_rng(3)
    factors = rng.normal(size=(4, 3, 3)) * 0.05
    covariances = factors @ factors.transpose(0, 2, 1) + 1e-4 * np.eye(3)
    means = rng.normal(size=(4, 3))
    handles = overlays.draw_ellipsoids(server, means, covariances, n_std=2.0)
    for handle, mean, sigma in zip(handles, means, covariances, strict=True):
        rotation = vtf.SO3(np.asarray(handle.wxyz)).as_matrix()
        shape = rotation @ np.diag(np.asarray(handle.scale) ** 2) @ rotation.T
        np.testing.assert_allclose(shape, 4.0 * sigma, atol=1e-9)
        np.testing.assert_allclose(handle.position, mean)
    with pytest.raises(ValueError, match="means, covariances"):
        overlays.draw_ellipsoids(server, means[:, :2], covariances)


def test_overlays_replace_what_they_drew_before(server: viser.ViserServer) -> None:
    paths = [np.cumsum(np.random.default_rng(k).normal(size=(30, 3)) * 0.01, axis=0) for k in range(3)]
    with FakeBrowser.connect(f"ws://127.0.0.1:{server.get_port()}") as browser:
        first = overlays.draw_paths(server, paths)
        assert [h.colors.reshape(-1, 3)[0].tolist() for h in first] == [list(c) for c in overlays.PALETTE[:3]]
        browser.wait_until(lambda: "/demonstrations/paths/path2" in browser.nodes)
        overlays.draw_paths(server, paths[:1])
        # The redraw removes every path and adds path0 again: wait for the whole exchange, not its first half.
        browser.wait_until(
            lambda: (
                sorted(n for n in browser.nodes if n.startswith("/demonstrations/paths/"))
                == ["/demonstrations/paths/path0"]
            )
        )
        assert sorted(n for n in browser.nodes if n.startswith("/demonstrations/paths/")) == [
            "/demonstrations/paths/path0"
        ]
        trials = overlays.draw_trials(server, paths, best=1)
        assert trials[1].thickness > trials[0].thickness
        assert tuple(trials[0].colors.reshape(-1, 3)[0]) == overlays.fade(overlays.TRIAL_COLOUR, 0.7)
        tube = overlays.draw_tube(server, paths[0], radius=0.01)
        assert tube.vertices.shape == (30 * 12, 3)

    class Obj:
        def __init__(self, name: str, kind: str) -> None:
            self.name, self.kind, self.position, self.size = name, kind, (0.3, 0.0, 0.35), (0.1, 0.1, 0.05)

    nodes = overlays.draw_objects(server, [Obj("box", "box"), Obj("keep_out", "forbidden")])
    assert nodes["keep_out"][1][0].opacity == pytest.approx(0.25)
    frame, parts = nodes["box"]  # an open box: a floor and four walls, no lid
    np.testing.assert_allclose(frame.position, (0.3, 0.0, 0.35))
    assert len(parts) == 5
    lows = [np.asarray(p.position) - np.asarray(p.dimensions) / 2 for p in parts]
    highs = [np.asarray(p.position) + np.asarray(p.dimensions) / 2 for p in parts]
    np.testing.assert_allclose(np.min(lows, axis=0), (-0.05, -0.05, -0.025))  # the box's extents
    np.testing.assert_allclose(np.max(highs, axis=0), (0.05, 0.05, 0.025))
    inside = np.array([0.0, 0.0, 0.0])  # the centre is open: no part covers it
    assert not any(np.all(np.abs(inside - p.position) <= np.asarray(p.dimensions) / 2) for p in parts[1:])
    with pytest.raises(ValueError, match="path"):
        overlays.draw_paths(server, [np.zeros((1, 3))])


def test_robot_view_in_one_browsers_own_scene() -> None:
    xml = '<mujoco><worldbody><body name="a"><freejoint/><geom size="0.1"/></body></worldbody></mujoco>'
    model = mujoco.MjModel.from_xml_string(xml)
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    views: list[render.RobotView] = []
    server.on_client_connect(lambda client: views.append(render.RobotView(client, model, root="/mine")))
    try:
        with FakeBrowser.connect(f"ws://127.0.0.1:{server.get_port()}") as browser:
            browser.wait_until(lambda: "/mine/body1/geom0" in browser.nodes)
            assert browser.owners["/mine/body1/geom0"] != ""  # client-scoped: other browsers do not see it
            views[0].update(np.array([[0, 0, 0], [0.1, 0.2, 0.3]]), np.array([[1, 0, 0, 0], [1, 0, 0, 0]]))
            browser.wait_until(lambda: browser.positions.get("/mine/body1") == pytest.approx((0.1, 0.2, 0.3)))
    finally:
        server.stop()


def test_demonstration_colours_keep_clear_of_the_plan_success_and_failure_colours() -> None:
    meanings = (
        overlays.PLAN_COLOUR, overlays.SUCCESS_COLOUR, overlays.FAILURE_COLOUR, overlays.TRIAL_COLOUR,
        overlays.WARNING_COLOUR,
    )  # fmt: skip
    assert len(set(meanings)) == len(meanings)
    for colour in overlays.PALETTE:
        assert (
            min(np.abs(np.subtract(colour, m)).sum() for m in meanings) > 90
        )  # a different hue, not a shade


def test_the_camera_frames_the_points_left_of_the_panel() -> None:
    from studio.ui.camera import MARGIN, VIEWS, frame_points, free_width

    rng = np.random.default_rng(1)
    points = rng.uniform([-0.1, -0.3, 0.2], [0.3, 0.2, 0.7], size=(40, 3))
    fov, aspect = np.radians(50.0), 1280 / 720
    tx = aspect * np.tan(fov / 2)
    left, right_edge = free_width(1280.0)
    assert right_edge == pytest.approx(1.0 - 2 * 340 / 1280) and free_width(600.0) == (-1.0, 1.0)
    for direction in VIEWS.values():
        position, look_at = frame_points(points, np.asarray(direction), fov, aspect, free=(left, right_edge))
        back = (position - look_at) / np.linalg.norm(position - look_at)
        np.testing.assert_allclose(back, np.asarray(direction) / np.linalg.norm(direction), atol=1e-12)
        forward = -back
        right = np.cross(forward, [0, 0, 1.0])
        right /= np.linalg.norm(right)
        q = points - position
        u = (q @ right) / (q @ forward) / tx  # -1 and 1: the image's left and right edges
        assert u.min() >= left - 1e-9 and u.max() <= right_edge + 1e-9  # nothing under the panel
        v = (q @ np.cross(right, forward)) / (q @ forward) / np.tan(fov / 2)
        centre, half = 0.5 * (left + right_edge), 0.5 * (right_edge - left)
        fill = max(np.abs(u - centre).max() / half, np.abs(v).max())
        assert fill == pytest.approx(1 / MARGIN, abs=0.02)  # filling the free part, with the margin
    with pytest.raises(ValueError, match="free"):
        frame_points(points, np.ones(3), fov, aspect, free=(0.5, 0.2))
