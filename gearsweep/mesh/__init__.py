"""Mesh stiffness of gear pairs from tooth geometry.

- :mod:`gearsweep.mesh.geometry`: standard involute spur pair, contact path, virtual gears
- :mod:`gearsweep.mesh.potential_energy`: tooth compliances (potential-energy method)
- :mod:`gearsweep.mesh.stiffness`: K(t) over a mesh period, spur and sliced (spiral) bevel
- :mod:`gearsweep.mesh.iso6336`: ISO 6336-1 method B single and mesh stiffness
- :mod:`gearsweep.mesh.plot`: the figure of ``gearsweep stiffness --plot``

See docs/models/mesh_stiffness.md.
"""

from __future__ import annotations

from gearsweep.mesh.iso6336 import IsoStiffness, iso_stiffness
from gearsweep.mesh.stiffness import (
    GearPairGeometry,
    GeometryError,
    MeshStiffness,
    geometry_from_physical,
    mesh_stiffness,
)

__all__ = [
    "GearPairGeometry",
    "GeometryError",
    "IsoStiffness",
    "MeshStiffness",
    "geometry_from_physical",
    "iso_stiffness",
    "mesh_stiffness",
]
