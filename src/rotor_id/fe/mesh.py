"""Axial mesh of a rotor: node positions with nodes where the geometry needs them.

>>> mesh = axial_mesh(1.0, required_m=[0.25], element_length_m=0.1)
>>> len(mesh.x_m), float(mesh.x_m[3])
(12, 0.25)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from ..geometry import Rotor

__all__ = [
    "AxialMesh",
    "axial_mesh",
    "rotor_mesh",
    "DEFAULT_ELEMENTS_ALONG_SHAFT",
    "DEFAULT_MIN_CORE_ELEMENTS",
    "POSITION_TOLERANCE_M",
]

#: Default element size is the shaft length divided by this (see :func:`rotor_mesh`).
DEFAULT_ELEMENTS_ALONG_SHAFT = 50
#: With the default size, the core gets at least this many elements.
DEFAULT_MIN_CORE_ELEMENTS = 12
#: Required positions closer than this are merged into one node.
POSITION_TOLERANCE_M = 1e-9


@dataclass(frozen=True)
class AxialMesh:
    """Node positions along the shaft axis, strictly increasing, shape (n_nodes,), m."""

    x_m: np.ndarray

    @property
    def n_nodes(self) -> int:
        return int(self.x_m.size)

    @property
    def n_elements(self) -> int:
        return self.n_nodes - 1

    def node_at(self, x_m: float) -> int:
        """Index of the node at ``x_m``; raises ``KeyError`` if there is none."""
        i = int(np.argmin(np.abs(self.x_m - x_m)))
        if abs(self.x_m[i] - x_m) > 1e3 * POSITION_TOLERANCE_M:
            raise KeyError(f"no node at x = {x_m!r} m")
        return i

    def element_midpoints_m(self) -> np.ndarray:
        return 0.5 * (self.x_m[:-1] + self.x_m[1:])


def axial_mesh(
    length_m: float,
    required_m: Iterable[float] = (),
    element_length_m: float | None = None,
    zones: Iterable[tuple[float, float, float]] = (),
) -> AxialMesh:
    """Nodes at 0, ``length_m`` and every required position; gaps split evenly.

    Each gap between consecutive required positions is divided into the
    fewest equal elements no longer than ``element_length_m``, or than ``h``
    for a gap inside a zone ``(start_m, end_m, h)``.
    """
    zones = list(zones)
    if not length_m > 0:
        raise ValueError(f"length_m must be positive, got {length_m!r}")
    h = length_m / DEFAULT_ELEMENTS_ALONG_SHAFT if element_length_m is None else float(element_length_m)
    if not (math.isfinite(h) and h > 0):
        raise ValueError(f"element_length_m must be positive and finite, got {element_length_m!r}")
    pts = sorted({0.0, float(length_m), *(float(x) for x in required_m)})
    for x in pts:
        if x < -POSITION_TOLERANCE_M or x > length_m + POSITION_TOLERANCE_M:
            raise ValueError(f"required node position {x!r} m lies off the shaft (0 to {length_m!r} m)")
    merged: list[float] = []
    for x in pts:
        x = min(max(x, 0.0), float(length_m))
        if not merged or x - merged[-1] > POSITION_TOLERANCE_M:
            merged.append(x)
    nodes = [merged[0]]
    for a, b in zip(merged[:-1], merged[1:]):
        h_gap = min([h] + [hz for (za, zb, hz) in zones if za - POSITION_TOLERANCE_M <= a and b <= zb + POSITION_TOLERANCE_M])
        n = max(1, math.ceil((b - a) / h_gap - 1e-9))
        nodes.extend(np.linspace(a, b, n + 1)[1:].tolist())
    nodes[-1] = float(length_m)
    return AxialMesh(x_m=np.array(nodes))


def rotor_mesh(rotor: Rotor, element_length_m: float | None = None, extra_positions_m: Iterable[float] = ()) -> AxialMesh:
    """Mesh of a rotor with nodes at every shaft step, core face, disc and extra position.

    Ring end plates are the core faces; rings hang off those nodes, so they need
    no node of their own. Default element size: shaft length / 50, and at most
    core length / 12 along the core. Frequencies converge as h^2 (h^4 for
    Euler-Bernoulli beams: the Timoshenko element's shear strain is constant
    per element, and the branched model's elastic layer is linear); at the
    default mesh the discretisation error is about 0.1 % on a beam of L/D = 3.
    """
    required = list(rotor.segment_edges_m)
    if rotor.core is not None:
        required += [rotor.core.start_m, rotor.core.end_m]
    required += [d.position_m for d in rotor.discs]
    required += list(extra_positions_m)
    length = rotor.shaft_length_m
    zones = []
    if element_length_m is None and rotor.core is not None:
        zones.append((rotor.core.start_m, rotor.core.end_m, rotor.core.length_m / DEFAULT_MIN_CORE_ELEMENTS))
    return axial_mesh(length, required, element_length_m, zones)
