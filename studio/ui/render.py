"""Draw a MuJoCo model in viser.

:class:`RobotView` puts one frame per body and one scene node per visual geom under it, then moves the frames
from ``data.xpos``/``data.xquat`` (MuJoCo and viser both write quaternions w, x, y, z). What the studio draws
around the robot (objects, demonstrations, model, plan, trials) is :mod:`studio.ui.overlays`.
"""

from __future__ import annotations

from collections.abc import Mapping

import mujoco
import numpy as np
import numpy.typing as npt
import viser

Target = viser.ViserServer | viser.ClientHandle
"""Where to draw: the shared scene of a server, or one browser's own scene."""

_DEFAULT_RGBA = np.array([0.5, 0.5, 0.5, 1.0], dtype=np.float32)
_FLOOR_EXTENT = 4.0  # [m] drawn size of an infinite plane


def _rgb(rgba: npt.ArrayLike) -> tuple[tuple[int, int, int], float | None]:
    """(RGB in 0-255, opacity or None when opaque) from an RGBA in [0, 1]."""
    rgba = np.clip(np.asarray(rgba, dtype=float), 0.0, 1.0)
    rgb = tuple(int(round(255 * c)) for c in rgba[:3])
    return rgb, (None if rgba[3] >= 1.0 else float(rgba[3]))  # type: ignore[return-value]


def geom_rgba(model: mujoco.MjModel, geom: int) -> np.ndarray:
    """The colour MuJoCo renders a geom with: its material's when the geom keeps the default rgba."""
    material = model.geom_matid[geom]
    if material >= 0 and np.allclose(model.geom_rgba[geom], _DEFAULT_RGBA):
        return model.mat_rgba[material].copy()
    return model.geom_rgba[geom].copy()


def visual_geoms(model: mujoco.MjModel) -> list[int]:
    """Geoms to draw: visible ones, without the collision-only group 3 when any other group exists."""
    visible = [g for g in range(model.ngeom) if geom_rgba(model, g)[3] > 0.0]
    if any(model.geom_group[g] < 3 for g in visible):
        visible = [g for g in visible if model.geom_group[g] < 3]
    return visible


def capsule_mesh(radius: float, half_length: float, segments: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) and triangles (F, 3) of a capsule along z: a cylinder of the given half length with
    hemispherical caps (MuJoCo's capsule)."""
    rings = segments // 2
    angles = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    polar = np.concatenate([np.linspace(0.0, np.pi / 2, rings + 1), np.linspace(np.pi / 2, np.pi, rings + 1)])
    offset = np.where(np.arange(polar.size) <= rings, half_length, -half_length)
    z = radius * np.cos(polar) + offset
    r = radius * np.sin(polar)
    vertices = np.stack(
        [np.outer(r, np.cos(angles)), np.outer(r, np.sin(angles)), np.repeat(z[:, None], segments, axis=1)],
        -1,
    ).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(polar.size - 1), np.arange(segments), indexing="ij")
    a, b = i * segments + j, i * segments + (j + 1) % segments
    c, d = a + segments, b + segments
    faces = np.concatenate([np.stack([a, c, b], -1), np.stack([b, c, d], -1)]).reshape(-1, 3)
    return vertices.astype(np.float32), faces.astype(np.uint32)


def tube_mesh(
    path: npt.ArrayLike, radius: float | npt.ArrayLike, segments: int = 12
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a tube along ``path`` (T, 3), with one radius or a radius per point."""
    path = np.asarray(path, dtype=float)
    radii = np.broadcast_to(np.asarray(radius, dtype=float), (len(path),))
    tangent = np.gradient(path, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
    helper = np.where(np.abs(tangent[:, [2]]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    normal = np.cross(tangent, helper)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    binormal = np.cross(tangent, normal)
    angles = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    ring = np.cos(angles)[None, :, None] * normal[:, None] + np.sin(angles)[None, :, None] * binormal[:, None]
    vertices = (path[:, None] + radii[:, None, None] * ring).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(len(path) - 1), np.arange(segments), indexing="ij")
    a, b = i * segments + j, i * segments + (j + 1) % segments
    faces = np.concatenate(
        [np.stack([a, a + segments, b], -1), np.stack([b, a + segments, b + segments], -1)]
    )
    return vertices.astype(np.float32), faces.reshape(-1, 3).astype(np.uint32)


def _add_geom(scene: viser.SceneApi, name: str, model: mujoco.MjModel, geom: int) -> viser.SceneNodeHandle:
    """One scene node for one geom, posed in its body's frame."""
    kind = mujoco.mjtGeom(model.geom_type[geom])
    size = model.geom_size[geom]
    color, opacity = _rgb(geom_rgba(model, geom))
    pose = {"position": model.geom_pos[geom].copy(), "wxyz": model.geom_quat[geom].copy()}
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return scene.add_box(name, color=color, dimensions=2.0 * size, opacity=opacity, **pose)
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return scene.add_icosphere(name, radius=float(size[0]), color=color, opacity=opacity, **pose)
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return scene.add_icosphere(name, radius=1.0, color=color, scale=tuple(size), opacity=opacity, **pose)
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:  # viser's cylinder is along z, as MuJoCo's
        return scene.add_cylinder(
            name, radius=float(size[0]), height=2.0 * float(size[1]), color=color, opacity=opacity, **pose
        )
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        vertices, faces = capsule_mesh(float(size[0]), float(size[1]))
        return scene.add_mesh_simple(name, vertices, faces, color=color, opacity=opacity, **pose)
    if kind == mujoco.mjtGeom.mjGEOM_PLANE:
        width, height = (2.0 * s if s > 0 else _FLOOR_EXTENT for s in size[:2])
        return scene.add_grid(
            name, width, height, plane="xy", cell_size=0.1, section_size=0.5, plane_color=color,
            plane_opacity=1.0 if opacity is None else opacity, **pose,
        )  # fmt: skip
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = model.geom_dataid[geom]
        start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        first, nface = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
        vertices = model.mesh_vert[start : start + count]
        faces = model.mesh_face[first : first + nface]
        return scene.add_mesh_simple(name, vertices, faces, color=color, opacity=opacity, **pose)
    raise ValueError(f"geom {geom}: type {kind.name} is not drawn; accepted: box, sphere, ellipsoid, "
                     "cylinder, capsule, plane, mesh")  # fmt: skip


class RobotView:
    """A MuJoCo model drawn in viser: a frame per body, a node per visual geom under it.

    Parameters
    ----------
    target : viser.ViserServer or viser.ClientHandle
        The shared scene (every browser) or one browser's own scene.
    model : mujoco.MjModel
        The model to draw; its geoms are read once here.
    root : str
        Scene-tree name under which the body frames live, ``{root}/body{b}``.

    Attributes
    ----------
    frames : list of viser.FrameHandle
        One per body, index = MuJoCo body id (body 0 is the world).
    geoms : dict of int to viser.SceneNodeHandle
        The node drawn for each visual geom, keyed by geom id.
    """

    def __init__(self, target: Target, model: mujoco.MjModel, root: str = "/robot") -> None:
        self.target = target
        self.model = model
        self.root = root.rstrip("/")
        scene = target.scene
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        self.body_ids = {
            name: b
            for b in range(model.nbody)
            if (name := mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b))
        }
        with target.atomic():
            self.frames = [
                scene.add_frame(
                    f"{self.root}/body{b}", show_axes=False, position=data.xpos[b], wxyz=data.xquat[b]
                )
                for b in range(model.nbody)
            ]
            self.geoms = {
                g: _add_geom(scene, f"{self.root}/body{model.geom_bodyid[g]}/geom{g}", model, g)
                for g in visual_geoms(model)
            }

    def update(self, xpos: npt.ArrayLike, xquat: npt.ArrayLike) -> None:
        """Move every body frame to ``xpos`` (nbody, 3) and ``xquat`` (nbody, 4; w, x, y, z), in one client
        update."""
        xpos, xquat = np.asarray(xpos, dtype=float), np.asarray(xquat, dtype=float)
        expected = (self.model.nbody,)
        if xpos.shape != expected + (3,) or xquat.shape != expected + (4,):
            raise ValueError(f"xpos, xquat: shapes {xpos.shape}, {xquat.shape}; expected {expected + (3,)}, "
                             f"{expected + (4,)}")  # fmt: skip
        with self.target.atomic():
            for frame, position, wxyz in zip(self.frames, xpos, xquat, strict=True):
                frame.position = position
                frame.wxyz = wxyz

    def update_poses(self, poses: Mapping[str, tuple[npt.ArrayLike, npt.ArrayLike]]) -> None:
        """Move the named bodies to ``{name: (position (3,), quaternion (4,))}`` (``World.body_poses()``);
        names this model lacks are ignored."""
        with self.target.atomic():
            for name, (position, wxyz) in poses.items():
                if (b := self.body_ids.get(name)) is not None:
                    self.frames[b].position = np.asarray(position, dtype=float)
                    self.frames[b].wxyz = np.asarray(wxyz, dtype=float)

    def remove(self) -> None:
        """Take the robot out of the scene."""
        self.target.scene.remove_by_name(self.root)
