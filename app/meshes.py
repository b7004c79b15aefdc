"""The static terrain of a compiled model as triangle meshes, for drawing the world anywhere.

Every geom welded to the world body (planes, heightfields, boxes, spheres, capsules, cylinders,
ellipsoids, meshes) becomes one ``trimesh.Trimesh`` in world coordinates with its colour, so a
viewer can show any scene file as MuJoCo compiled it without knowing MJCF.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh
from numpy.typing import NDArray

from ..core.world.appearance import plain_colour

INFINITE_PLANE_HALF_SIZE = 50.0  # a plane of size 0 is infinite in MuJoCo; draw this much
VISIBLE_GROUPS = (0, 1, 2)  # MuJoCo's viewer shows these geom groups by default


@dataclass(frozen=True)
class GeomMesh:
    """One static geom as a mesh in world coordinates, with its RGBA colour (0..1)."""

    name: str
    mesh: trimesh.Trimesh
    rgba: tuple[float, float, float, float]
    kind: str  # MuJoCo's geom type name without the prefix: "plane", "hfield", "box", ...
    infinite: bool = False  # a plane of size 0: drawn INFINITE_PLANE_HALF_SIZE around a point

    @property
    def is_plane(self) -> bool:
        return self.kind == "plane"


def _plane(size: NDArray[np.float64]) -> trimesh.Trimesh:
    """A rectangle in the local x-y plane (half sizes; 0 means infinite)."""
    hx = size[0] if size[0] > 0 else INFINITE_PLANE_HALF_SIZE
    hy = size[1] if size[1] > 0 else INFINITE_PLANE_HALF_SIZE
    vertices = np.array([[-hx, -hy, 0], [hx, -hy, 0], [hx, hy, 0], [-hx, hy, 0]], dtype=float)
    return trimesh.Trimesh(vertices, np.array([[0, 1, 2], [0, 2, 3]]), process=False)


def _heightfield(model: mujoco.MjModel, hfield: int) -> trimesh.Trimesh:
    """The top surface of a heightfield from ``hfield_data`` (rows along y, columns along x)."""
    nrow, ncol = int(model.hfield_nrow[hfield]), int(model.hfield_ncol[hfield])
    sx, sy, top, _bottom = model.hfield_size[hfield]
    adr = int(model.hfield_adr[hfield])
    heights = model.hfield_data[adr : adr + nrow * ncol].reshape(nrow, ncol) * top
    xs, ys = np.meshgrid(np.linspace(-sx, sx, ncol), np.linspace(-sy, sy, nrow))
    vertices = np.column_stack([xs.ravel(), ys.ravel(), heights.ravel()])
    index = np.arange(nrow * ncol).reshape(nrow, ncol)
    a, b = index[:-1, :-1].ravel(), index[:-1, 1:].ravel()
    c, d = index[1:, 1:].ravel(), index[1:, :-1].ravel()
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return trimesh.Trimesh(vertices, faces, process=False)


def _mesh_asset(model: mujoco.MjModel, mesh: int) -> trimesh.Trimesh:
    """A mesh asset's vertices and faces as compiled (already in the geom's frame)."""
    vadr, vnum = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
    fadr, fnum = int(model.mesh_faceadr[mesh]), int(model.mesh_facenum[mesh])
    vertices = model.mesh_vert[vadr : vadr + vnum].astype(float)
    faces = model.mesh_face[fadr : fadr + fnum]
    return trimesh.Trimesh(vertices, faces, process=False)


def geom_local_mesh(model: mujoco.MjModel, geom: int) -> trimesh.Trimesh | None:
    """Geom ``geom`` as a mesh in its own frame; None for types with no surface to draw."""
    kind = mujoco.mjtGeom(int(model.geom_type[geom]))
    size = model.geom_size[geom]
    G = mujoco.mjtGeom
    if kind == G.mjGEOM_PLANE:
        return _plane(size)
    if kind == G.mjGEOM_HFIELD:
        return _heightfield(model, int(model.geom_dataid[geom]))
    if kind == G.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=3, radius=size[0])
    if kind == G.mjGEOM_ELLIPSOID:
        sphere = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
        sphere.apply_scale(size[:3])
        return sphere
    if kind == G.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(height=2 * size[1], radius=size[0], count=[24, 24])
    if kind == G.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=32)
    if kind == G.mjGEOM_BOX:
        return trimesh.creation.box(extents=2 * size[:3])
    if kind == G.mjGEOM_MESH:
        return _mesh_asset(model, int(model.geom_dataid[geom]))
    return None


def geom_rgba(model: mujoco.MjModel, geom: int) -> tuple[float, float, float, float]:
    """The colour MuJoCo would show: the material's (times its texture's mean) or the geom's."""
    return tuple(float(v) for v in plain_colour(model, geom))  # type: ignore[return-value]


def static_geom_meshes(model: mujoco.MjModel) -> list[GeomMesh]:
    """Every visible geom fixed to the world, as a world-frame mesh (from a fresh forward pass)."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    meshes = []
    for geom in range(model.ngeom):
        body = int(model.geom_bodyid[geom])
        if int(model.body_weldid[body]) != 0 or int(model.geom_group[geom]) not in VISIBLE_GROUPS:
            continue
        rgba = geom_rgba(model, geom)
        local = geom_local_mesh(model, geom)
        if local is None or rgba[3] <= 0.0:
            continue
        transform = np.eye(4)
        transform[:3, :3] = data.geom_xmat[geom].reshape(3, 3)
        transform[:3, 3] = data.geom_xpos[geom]
        local.apply_transform(transform)
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom) or f"geom{geom}"
        kind = mujoco.mjtGeom(int(model.geom_type[geom])).name.removeprefix("mjGEOM_").lower()
        infinite = kind == "plane" and bool((model.geom_size[geom][:2] <= 0).any())
        meshes.append(GeomMesh(name, local, rgba, kind, infinite))
    return meshes
