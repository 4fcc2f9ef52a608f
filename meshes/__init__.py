"""Meshes for the plate: structured grids (:mod:`meshes.structured`) and gmsh meshes that follow
every patch boundary (:mod:`meshes.gmsh_mesh`).  :func:`mesh_for_scene` picks by ``[mesh] mesher``."""

from meshes.gmsh_mesh import gmsh_mesh
from meshes.structured import Mesh, element_patches, scene_mesh

__all__ = ["Mesh", "element_patches", "mesh_for_scene", "scene_mesh"]


def mesh_for_scene(scene):
    """The scene's mesh: ``[mesh] mesher = "structured"`` (default) or ``"gmsh"``."""
    if scene.mesh.mesher == "gmsh":
        return gmsh_mesh(scene)
    return scene_mesh(scene)
