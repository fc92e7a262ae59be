"""The model's prism meshes, one per shape, resized in place (no recompile).

The model holds one convex prism mesh per shape registered when it was built, compiled at unit
circumradius and centred on its centroid. :meth:`PrismMeshes.scale` scales a mesh's vertices
in place: an axis-aligned scaling, radial and along the prism axis, keeps the convex hull's
topology, so MuJoCo's hull graph stays valid; normals, the bounding-volume hierarchy and the
geom's bounding volumes follow. A renderer must re-upload a changed mesh: compare
:attr:`PrismMeshes.versions` with the copy it saw last and call
``mujoco.mjr_uploadMesh(model, context, mesh_id)`` for each id that differs
(:class:`ebvs_gym.camera.FrameRenderer` does so given ``mesh_versions``).
"""

from __future__ import annotations

from collections.abc import Mapping

import mujoco
import numpy as np

from ebvs_gym.sim.model import REFERENCE_PRISM_HEIGHT

__all__ = ["PrismMeshes"]


class PrismMeshes:
    """Each shape's mesh, scaled to a circumradius and height.

    Args:
        model: the compiled scene model.
        shape_geoms: each shape's geom id (its mesh is that geom's).
    """

    def __init__(self, model: mujoco.MjModel, shape_geoms: Mapping[str, int]) -> None:
        self.model = model
        self._geoms = dict(shape_geoms)
        self._meshes = {s: model.geom_dataid[g] for s, g in self._geoms.items()}
        self._reference = {}
        for shape, geom in self._geoms.items():
            rotation = np.zeros(9)
            mujoco.mju_quat2Mat(rotation, model.geom_quat[geom])
            # The prism axis in the mesh frame (MuJoCo re-orients meshes to principal axes).
            axis = rotation.reshape(3, 3).T @ np.array([0.0, 0.0, 1.0])
            self._reference[shape] = (self._arrays(self._meshes[shape], copy=True), axis)
        self._versions = np.zeros(model.nmesh, dtype=np.int64)
        self._size = {s: (1.0, REFERENCE_PRISM_HEIGHT) for s in self._geoms}

    @property
    def versions(self) -> np.ndarray:
        """Per mesh id, how many times its vertices changed (a copy; see the module doc)."""
        return self._versions.copy()

    def scale(self, shape: str, radius: float, height: float) -> None:
        """Scale the shape's mesh to (circumradius, height) in place; nothing if it is so."""
        if self._size[shape] == (radius, height):
            return
        reference, axis = self._reference[shape]
        s_r, s_h = radius, height / REFERENCE_PRISM_HEIGHT  # the reference radius is 1
        scale = s_r * np.eye(3) + (s_h - s_r) * np.outer(axis, axis)  # symmetric
        inverse = np.linalg.inv(scale)
        live = self._arrays(self._meshes[shape])
        verts = reference["vert"] @ scale
        live["vert"][:] = verts
        for key in ("normal", "polynormal"):  # normals transform by S^-T (= S^-1)
            normals = reference[key] @ inverse
            live[key][:] = normals / np.linalg.norm(normals, axis=1, keepdims=True)
        bvh = reference["bvh"]  # rows: box centre (3), half sizes (3), mesh frame
        live["bvh"][:, :3] = bvh[:, :3] @ scale
        live["bvh"][:, 3:] = bvh[:, 3:] @ np.abs(scale)
        geom = self._geoms[shape]
        lo, hi = verts.min(axis=0), verts.max(axis=0)
        self.model.geom_aabb[geom] = np.concatenate([(lo + hi) / 2, (hi - lo) / 2])
        # As MuJoCo's compiler sets them for meshes: size = max |coordinate| per axis,
        # rbound = |size| (a sphere about the geom origin enclosing that box).
        self.model.geom_size[geom] = np.abs(verts).max(axis=0)
        self.model.geom_rbound[geom] = np.linalg.norm(self.model.geom_size[geom])
        self._size[shape] = (radius, height)
        self._versions[self._meshes[shape]] += 1

    def _arrays(self, mesh: int, copy: bool = False) -> dict[str, np.ndarray]:
        """Views (or copies) of one mesh's geometric arrays in the model."""
        m = self.model
        v0, nv = m.mesh_vertadr[mesh], m.mesh_vertnum[mesh]
        n0, nn = m.mesh_normaladr[mesh], m.mesh_normalnum[mesh]
        p0, pn = m.mesh_polyadr[mesh], m.mesh_polynum[mesh]
        b0, bn = m.mesh_bvhadr[mesh], m.mesh_bvhnum[mesh]
        arrays = {
            "vert": m.mesh_vert[v0 : v0 + nv],
            "normal": m.mesh_normal[n0 : n0 + nn],
            "polynormal": m.mesh_polynormal[p0 : p0 + pn],
            "bvh": m.bvh_aabb[b0 : b0 + bn],
        }
        return {k: v.copy() for k, v in arrays.items()} if copy else arrays
