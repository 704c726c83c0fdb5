"""Where the shaft's nodes are when the core's faces move (``core_position``, ``core_length``).

The mesh follows the core: the core's two faces move (by ``core_offset_m`` and
symmetrically by the core's length change), and every node between a face and
its neighbouring *fixed anchor* moves with it, linearly in its nominal position,
so the number of elements and their order never change and the node positions
are smooth (affine) functions of the parameters, CasADi-differentiable. Fixed
anchors are the shaft ends, the shaft steps *not* at a core face, and the
discs. A shaft step at a core face (the core's seat) moves with the face: a
wrong core position in a drawing or a reconstruction moves its seat too.
Extra nodes (accelerometer stations) are ordinary nodes and move with their
zone; readers of deflections between nodes use the nominal element geometry
(an error of the order of the shift in the station position).

>>> from rotor_id.geometry import Core, Material, Rotor, ShaftSegment
>>> rotor = Rotor("r", Material(2.05e11, 0.29, 7850.0), (ShaftSegment(0.3, 0.07), ShaftSegment(0.2, 0.09),
...               ShaftSegment(0.3, 0.07)), core=Core(start_m=0.3, length_m=0.2, outer_diameter_m=0.22, mass_kg=40.0))
>>> [round(v, 9) for v in face_room_m(rotor)]
[0.3, 0.3]
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..fe.mesh import POSITION_TOLERANCE_M, AxialMesh
from ..geometry import Rotor
from .modifiers import Modifiers

__all__ = ["fixed_anchors_m", "face_room_m", "face_positions", "shaft_node_positions"]

_AT = 1e3 * POSITION_TOLERANCE_M  # the mesh's own "same position" tolerance


def fixed_anchors_m(rotor: Rotor) -> list[float]:
    """Positions that never move: shaft ends, shaft steps away from the core's faces, discs, m (sorted)."""
    faces = (rotor.core.start_m, rotor.core.end_m) if rotor.core is not None else ()
    pts = {0.0, rotor.shaft_length_m}
    pts |= {float(x) for x in rotor.segment_edges_m if all(abs(x - f) > _AT for f in faces)}
    pts |= {float(d.position_m) for d in rotor.discs}
    return sorted(pts)


def face_room_m(rotor: Rotor) -> tuple[float, float]:
    """Distance from the core's left face to the fixed anchor before it, and from its right face to the one after, m."""
    anchors = np.array(fixed_anchors_m(rotor))
    start, end = rotor.core.start_m, rotor.core.end_m
    before = anchors[anchors < start - _AT]
    after = anchors[anchors > end + _AT]
    return (float(start - before.max()) if before.size else 0.0, float(after.min() - end) if after.size else 0.0)


def face_positions(rotor: Rotor, modifiers: Modifiers) -> tuple[Any, Any]:
    """Moved positions of the core's left and right faces (floats or CasADi expressions), m."""
    core = rotor.core
    half_change = 0.5 * (modifiers.core_length_factor - 1.0) * core.length_m
    return core.start_m + modifiers.core_offset_m - half_change, core.end_m + modifiers.core_offset_m + half_change


def shaft_node_positions(rotor: Rotor, mesh: AxialMesh, modifiers: Modifiers) -> list[Any]:
    """Position of every shaft node, floats where fixed, CasADi expressions where a face moves them, m."""
    x0 = [float(v) for v in mesh.x_m]
    if rotor.core is None or not modifiers.moves_core_faces:
        return x0
    start, end = face_positions(rotor, modifiers)
    anchors = [(a, a, True) for a in fixed_anchors_m(rotor)]
    anchors += [(rotor.core.start_m, start, False), (rotor.core.end_m, end, False)]
    anchors.sort(key=lambda anchor: anchor[0])
    nominal = np.array([a[0] for a in anchors])
    out: list[Any] = []
    for x in x0:
        k = int(np.argmin(np.abs(nominal - x)))
        if abs(nominal[k] - x) <= _AT:
            out.append(anchors[k][1])
            continue
        i = int(np.searchsorted(nominal, x)) - 1  # anchors[i] < x < anchors[i + 1]
        (a0, a1, a_fixed), (b0, b1, b_fixed) = anchors[i], anchors[i + 1]
        t = (x - a0) / (b0 - a0)
        out.append(x if a_fixed and b_fixed else a1 + t * (b1 - a1))
    return out
