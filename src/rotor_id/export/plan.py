"""A built core model as the pieces a rotordynamics code is made of (no ROSS import here).

:func:`rotordynamic_plan` walks the elements of an :class:`~rotor_id.models.FEModel`
at given parameter values and turns each into what ROSS (and codes like it) can
hold:

- every Timoshenko beam becomes a cylindrical :class:`BeamSection` (outer and
  inner diameter, E, G, rho) that reproduces its ``EI``, ``kappa G A``, ``rho A``
  and ``rho I`` exactly with the model's shear-coefficient formula; superposed
  beams on the same two nodes (the unbranched model's core on the shaft) stay two
  sections on the same station, their matrices adding as in the FE model;
- every rigid disc or ring becomes a :class:`LumpedMass` on its node; a body
  whose centre of gravity sits off its node (a shorting ring hanging from the end
  plate) keeps its mass and its inertia about the node (parallel axis), and
  loses the mass-rotation coupling ``m e`` (recorded in :attr:`RotordynamicPlan.notes`);
- the branched model's elastic layer becomes translational :class:`Link` springs
  between each shaft node and the core node at the same position, each end of a
  layer element taking half of its stiffness (a lumped layer: the FE model's
  layer is consistent; both converge to the same continuous layer).

Rotational links (the ``interface_rotation`` extension) and beams without
shear deformation or rotary inertia have no such counterpart and raise
:class:`~rotor_id.errors.ModelError`.

>>> from rotor_id.geometry import Material, Rotor, ShaftSegment
>>> from rotor_id.models import build_model
>>> rotor = Rotor("bar", Material(2.1e11, 0.3, 7800.0), (ShaftSegment(1.0, 0.05, 0.01),))
>>> plan = rotordynamic_plan(build_model(rotor, "shaft", element_length_m=0.25))
>>> [(s.node, round(s.outer_diameter_m, 9), round(s.inner_diameter_m, 9)) for s in plan.shafts[0]][:2]
[(0, 0.05, 0.01), (1, 0.05, 0.01)]
>>> round(plan.shafts[0][0].youngs_modulus_pa / 1e9, 6), plan.links, plan.masses
(210.0, (), ())
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass, fields, replace
from typing import Any

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from ..errors import ModelError
from ..fe.elements import ElasticLayer, RigidDisc, RotationalLayer, RotationalSpring, TimoshenkoBeam, TranslationalSpring
from ..fe.sections import area_m2, second_moment_m4, shear_coefficient
from ..models.base import FEModel

__all__ = [
    "BeamSection",
    "LumpedMass",
    "Link",
    "RotordynamicPlan",
    "rotordynamic_plan",
    "beam_section",
    "numeric_elements",
    "ross_shear_coefficient",
]

#: A lever (rigid, massless arm to a body's centre of gravity) is this many times stiffer
#: than the beam element it extends, and this much lighter: stiff enough that the
#: frequencies move by less than 1e-4 relative, soft enough to keep the eigenproblem well
#: conditioned (chosen, not tuned; measured: the branched ROSS frequencies then differ from
#: ours by the layer lumping alone, to 1e-5 relative).
LEVER_STIFFNESS_FACTOR = 1.0e3
LEVER_DENSITY_FACTOR = 1.0e-6
#: Thinnest tube a section is solved for (inner/outer diameter ratio).
_MAX_DIAMETER_RATIO = 1.0 - 1e-9


@dataclass(frozen=True)
class BeamSection:
    """A cylindrical beam element of a rotordynamics code, SI units.

    ``node`` is its left node (the right one is ``node + 1``); ``group`` the beam
    it belongs to (``"shaft"`` or ``"core"``).
    """

    node: int
    group: str
    length_m: float
    outer_diameter_m: float
    inner_diameter_m: float
    youngs_modulus_pa: float
    shear_modulus_pa: float
    density_kg_m3: float

    @property
    def poisson_ratio(self) -> float:
        return self.youngs_modulus_pa / (2.0 * self.shear_modulus_pa) - 1.0


@dataclass(frozen=True)
class LumpedMass:
    """A rigid body on a node: mass (kg), diametral and polar inertia about the node (kg m^2)."""

    node: int
    mass_kg: float
    diametral_inertia_kg_m2: float
    polar_inertia_kg_m2: float


@dataclass(frozen=True)
class Link:
    """A translational spring between two nodes' lateral deflections (both planes), N/m."""

    node: int
    linked_node: int
    stiffness_n_m: float


@dataclass(frozen=True)
class RotordynamicPlan:
    """What :func:`rotordynamic_plan` made of a model.

    Attributes
    ----------
    model_name, rotor_name: the model's and the rotor's names.
    parameter_values: the model's parameters used, shape (n_parameters,).
    shear_formula: ``"hutchinson"`` or ``"cowper"``, as the sections' kappa must be computed.
    shafts: one tuple of sections per beam, the shaft first (and the core's, for
        ``branched``), each ordered by node.
    masses: lumped rigid bodies.
    links: translational springs between the shaft and the core.
    node_x_m: axial position of every node, shape (n_nodes,), m.
    notes: what did not carry over exactly, one sentence each.
    """

    model_name: str
    rotor_name: str
    parameter_values: np.ndarray
    shear_formula: str
    shafts: tuple[tuple[BeamSection, ...], ...]
    masses: tuple[LumpedMass, ...]
    links: tuple[Link, ...]
    node_x_m: np.ndarray
    notes: tuple[str, ...]


def numeric_elements(model: FEModel, values: Any = None) -> list[Any]:
    """The model's elements with every CasADi property evaluated at ``values`` (floats)."""
    p = model.check_values(values)
    slots: list[tuple[int, str]] = []
    exprs: list[ca.SX] = []
    for i, element in enumerate(model.elements):
        for f in fields(element):
            v = getattr(element, f.name)
            if isinstance(v, (ca.SX, ca.MX, ca.DM)):
                slots.append((i, f.name))
                exprs.append(ca.SX(v))
    out = list(model.elements)
    if not exprs:
        return out
    numbers = np.array(ca.Function("properties", [model.p_sx], [ca.vertcat(*exprs)])(p)).ravel()
    changes: dict[int, dict[str, float]] = defaultdict(dict)
    for (i, name), v in zip(slots, numbers):
        changes[i][name] = float(v)
    for i, kw in changes.items():
        out[i] = replace(out[i], **kw)
    return out


def _diameter_ratio(kappa_needed: float, poisson_ratio: float, formula: str) -> float:
    """Inner/outer diameter ratio whose shear coefficient is ``kappa_needed``."""
    f = lambda r: shear_coefficient(r, poisson_ratio, formula) - kappa_needed  # noqa: E731
    lo, hi = f(0.0), f(_MAX_DIAMETER_RATIO)
    if abs(lo) <= 1e-12 * kappa_needed:
        return 0.0
    if lo * hi > 0.0:
        raise ModelError(
            f"a beam's shear stiffness needs a shear coefficient {kappa_needed:.6g}, outside what a "
            f"cylindrical section of Poisson ratio {poisson_ratio} can have ({shear_coefficient(_MAX_DIAMETER_RATIO, poisson_ratio, formula):.4g} "
            f"to {shear_coefficient(0.0, poisson_ratio, formula):.4g}): it cannot be exported as one"
        )
    return float(brentq(f, 0.0, _MAX_DIAMETER_RATIO, xtol=1e-15, rtol=1e-14))


def ross_shear_coefficient(diameter_ratio: float, poisson_ratio: float, method: str) -> float:
    """The shear coefficient exactly as ROSS 2.3's ``ShaftElement`` computes it (dimensionless).

    ROSS's ``"cowper"`` is Cowper's formula (as :func:`~rotor_id.fe.sections.shear_coefficient`);
    its ``"hutchinson"`` has ``(1 + nu)`` where Hutchinson (2001) has ``(1 + nu)^2``, so it is
    ours divided by ``1 + nu``:

    >>> from rotor_id.fe.sections import shear_coefficient
    >>> round(ross_shear_coefficient(0.3, 0.29, "hutchinson") * 1.29 / shear_coefficient(0.3, 0.29, "hutchinson"), 12)
    1.0
    """
    if method == "cowper":
        return shear_coefficient(diameter_ratio, poisson_ratio, "cowper")
    return shear_coefficient(diameter_ratio, poisson_ratio, "hutchinson") / (1.0 + poisson_ratio)


def _ross_shear_modulus(kga: float, *, area: float, e: float, r: float, method: str, poisson_ratio: float) -> float:
    """The G (Pa) for which ROSS's ``kappa(r, E/(2G) - 1) G A`` equals ``kga``.

    Solved for the material's Poisson ratio ``E/(2G) - 1`` between -0.5 and 0.5,
    over which ROSS's ``kappa G A`` falls monotonically.
    """
    f = lambda nu: ross_shear_coefficient(r, nu, method) * e / (2.0 * (1.0 + nu)) * area / kga - 1.0  # noqa: E731
    if abs(f(poisson_ratio)) < 1e-13:
        return e / (2.0 * (1.0 + poisson_ratio))
    lo, hi = -0.5, 0.5 - 1e-9
    if f(lo) * f(hi) > 0.0:
        raise ModelError(f"no shear modulus gives ROSS's {method} section the shear stiffness {kga:.6g} N")
    nu = float(brentq(f, lo, hi, xtol=1e-15, rtol=1e-14))
    return e / (2.0 * (1.0 + nu))


def beam_section(beam: TimoshenkoBeam, *, node: int, group: str, poisson_ratio: float, formula: str) -> BeamSection:
    """The cylindrical ROSS section with ``beam``'s EI, kappa G A, rho A and rho I (numeric properties).

    The diameters: ``rho I / rho A = (d_o^2 + d_i^2) / 16`` fixes the sum of their
    squares and, with the material's Poisson ratio ``nu``,
    ``kappa G A = kappa(d_i/d_o, nu) EI rho A / (2 (1 + nu) rho I)`` their ratio, so
    a beam cut from a real section gets that section back. Then ``E = EI / I``,
    ``rho = rho A / A``, and ``G`` such that ROSS's own shear coefficient
    (:func:`ross_shear_coefficient`, method ``formula``) gives ``kappa G A``: the
    real ``G`` for Cowper, a larger one for ROSS's Hutchinson.
    """
    ei, kga = beam.bending_stiffness_n_m2, beam.shear_stiffness_n
    mu, j = beam.mass_per_length_kg_m, beam.rotary_inertia_per_length_kg_m
    if kga is None or not j > 0.0:
        raise ModelError(
            "only beams with shear deformation and rotary inertia can be exported "
            "(ModelOptions shaft_shear, core_shear and rotary_inertia must stay True)"
        )
    nu = poisson_ratio
    kappa_needed = kga * j * 2.0 * (1.0 + nu) / (ei * mu)
    r = _diameter_ratio(kappa_needed, nu, formula)
    outer = math.sqrt(16.0 * j / (mu * (1.0 + r * r)))
    inner = r * outer
    area, inertia = area_m2(outer, inner), second_moment_m4(outer, inner)
    e = ei / inertia
    g = _ross_shear_modulus(kga, area=area, e=e, r=r, method=formula, poisson_ratio=nu)
    return BeamSection(
        node=node,
        group=group,
        length_m=float(beam.length_m),
        outer_diameter_m=outer,
        inner_diameter_m=inner,
        youngs_modulus_pa=e,
        shear_modulus_pa=g,
        density_kg_m3=mu / area,
    )


def _group_of(model: FEModel) -> dict[int, str]:
    return {n: g for g, nodes in model.node_groups.items() for n in nodes}


def _sections(beams: list[TimoshenkoBeam], model: FEModel) -> tuple[tuple[BeamSection, ...], ...]:
    group_of = _group_of(model)
    nu, formula = model.rotor.material.poisson_ratio, model.options.shear_formula
    by_group: dict[str, list[BeamSection]] = defaultdict(list)
    for beam in beams:
        a, b = beam.nodes
        group = group_of.get(a)
        if b != a + 1 or group is None or group_of.get(b) != group:
            raise ModelError(f"beam on nodes {beam.nodes} does not join two neighbouring nodes of one beam")
        by_group[group].append(beam_section(beam, node=a, group=group, poisson_ratio=nu, formula=formula))
    order = ["shaft"] + sorted(g for g in by_group if g != "shaft")
    return tuple(tuple(sorted(by_group[g], key=lambda s: s.node)) for g in order if g in by_group)


def _masses(discs: list[RigidDisc], levered: dict[int, int]) -> tuple[tuple[LumpedMass, ...], list[str]]:
    """Lumped bodies; ``levered`` maps the index of a disc hung on a lever to the lever's end node."""
    out, offsets = [], []
    for i, d in enumerate(discs):
        m, e = float(d.mass_kg), float(d.offset_m)
        if i in levered:
            out.append(LumpedMass(levered[i], m, float(d.diametral_inertia_kg_m2), float(d.polar_inertia_kg_m2)))
            continue
        if e != 0.0:
            offsets.append(f"{m:.4g} kg at {e:+.4g} m")
        out.append(LumpedMass(d.node, m, float(d.diametral_inertia_kg_m2) + m * e * e, float(d.polar_inertia_kg_m2)))
    notes = []
    if offsets:
        notes.append(
            "rigid bodies whose centre of gravity is off their node (" + "; ".join(offsets) + ") are lumped on the "
            "node with their diametral inertia about it (parallel axis): their mass-rotation coupling m e is lost"
        )
    if levered:
        notes.append(
            f"rigid bodies hung off the end of a second beam (the branched core's rings) sit at their centre of gravity "
            f"on a lever: a massless element {LEVER_STIFFNESS_FACTOR:g} times as stiff as the beam's end element "
            f"(density x {LEVER_DENSITY_FACTOR:g})"
        )
    return tuple(out), notes


def _levers(model: FEModel, discs: list[RigidDisc]) -> dict[tuple[str, str], tuple[int, float]]:
    """``(group, side) -> (disc index, offset m)`` for bodies hung outward off a second beam's end node (one per end)."""
    group_of = _group_of(model)
    found: dict[tuple[str, str], list[tuple[int, float]]] = defaultdict(list)
    for i, d in enumerate(discs):
        group, e = group_of.get(d.node), float(d.offset_m)
        if group in (None, "shaft") or e == 0.0:
            continue
        nodes = model.node_groups[group]
        if d.node == nodes[0] and e < 0.0:
            found[(group, "left")].append((i, e))
        elif d.node == nodes[-1] and e > 0.0:
            found[(group, "right")].append((i, e))
    return {key: hits[0] for key, hits in found.items() if len(hits) == 1}


def _renumber(
    model: FEModel,
    shafts: tuple[tuple[BeamSection, ...], ...],
    levers: dict[tuple[str, str], tuple[int, float]],
    x_old: np.ndarray,
) -> tuple[tuple[tuple[BeamSection, ...], ...], dict[int, int], dict[int, int], np.ndarray]:
    """Give each beam consecutive node numbers after the previous beam's, levers included.

    ``x_old`` are the model's node positions (m) at the parameter values. Returns the
    sections, the old-to-new node map, the lever end node of each levered disc, and
    every new node's position (m).
    """
    node_map: dict[int, int] = {n: n for n in model.node_groups["shaft"]}
    x_new = [float(x_old[n]) for n in model.node_groups["shaft"]]
    lever_node: dict[int, int] = {}
    out = [shafts[0]]
    for sections in shafts[1:]:
        group = sections[0].group
        old = list(model.node_groups[group])
        left, right = levers.get((group, "left")), levers.get((group, "right"))
        base = len(x_new)
        first = base + (1 if left else 0)
        node_map.update({n: first + i for i, n in enumerate(old)})
        moved = [replace(s, node=node_map[s.node]) for s in sections]
        stiff = dict(
            youngs_modulus_pa=LEVER_STIFFNESS_FACTOR * moved[0].youngs_modulus_pa,
            shear_modulus_pa=LEVER_STIFFNESS_FACTOR * moved[0].shear_modulus_pa,
            density_kg_m3=LEVER_DENSITY_FACTOR * moved[0].density_kg_m3,
        )
        if left:
            lever_node[left[0]] = base
            x_new.append(float(x_old[old[0]]) + left[1])
            moved.insert(0, replace(moved[0], node=base, length_m=-left[1], **stiff))
        x_new.extend(float(x_old[n]) for n in old)
        if right:
            end = first + len(old)
            lever_node[right[0]] = end
            x_new.append(float(x_old[old[-1]]) + right[1])
            moved.append(replace(moved[-1], node=end - 1, length_m=right[1], **stiff))
        out.append(tuple(moved))
    return tuple(out), node_map, lever_node, np.array(x_new)


def _links(elements: list[Any]) -> tuple[tuple[Link, ...], list[str]]:
    k_pair: dict[tuple[int, int], float] = defaultdict(float)
    layered = False
    for el in elements:
        if isinstance(el, RotationalLayer | RotationalSpring):
            raise ModelError(
                "the model links section rotations (a rotational interface): a ROSS link (BearingElement "
                "with n_link) holds translations only, so the model cannot be exported"
            )
        if isinstance(el, ElasticLayer):
            layered = True
            half = 0.5 * float(el.stiffness_per_length_n_m2) * float(el.length_m)
            for a, b in zip(el.nodes_a, el.nodes_b):
                k_pair[(a, b)] += half
        elif isinstance(el, TranslationalSpring):
            k_pair[(el.node_a, el.node_b)] += float(el.stiffness)
    links = tuple(Link(a, b, k) for (a, b), k in sorted(k_pair.items()))
    notes = ["the core-shaft elastic layer is lumped: each node pair carries half of each adjacent layer element's stiffness"] if layered else []
    return links, notes


def rotordynamic_plan(model: FEModel, values: Any = None) -> RotordynamicPlan:
    """The model at ``values`` (``None``: its defaults) as beam sections, lumped masses and links."""
    p = model.check_values(values)
    elements = numeric_elements(model, p)
    known = (TimoshenkoBeam, RigidDisc, ElasticLayer, TranslationalSpring, RotationalLayer, RotationalSpring)
    for el in elements:
        if not isinstance(el, known):
            raise ModelError(f"the model holds a {type(el).__name__}, which has no rotordynamic counterpart")
    discs = [e for e in elements if isinstance(e, RigidDisc)]
    levers = _levers(model, discs)
    shafts, node_map, lever_node, node_x = _renumber(model, _sections([e for e in elements if isinstance(e, TimoshenkoBeam)], model), levers, model.node_positions_m(p))
    masses, mass_notes = _masses([replace(d, node=node_map[d.node]) for d in discs], lever_node)
    links, link_notes = _links(elements)
    links = tuple(replace(k, node=node_map[k.node], linked_node=node_map[k.linked_node]) for k in links)
    return RotordynamicPlan(
        model_name=model.name,
        rotor_name=model.rotor.name,
        parameter_values=p,
        shear_formula=model.options.shear_formula,
        shafts=shafts,
        masses=masses,
        links=links,
        node_x_m=node_x,
        notes=tuple(mass_notes + link_notes),
    )
