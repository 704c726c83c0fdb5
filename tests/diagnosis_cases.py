"""Diagnosis cases on exact reference truths: the generator behind benchmarks/bench_diagnosis.py.

A plain module (not a test file): tests and benchmarks import it. Every truth is the exact,
mesh-free reference solver (:mod:`rotor_id.reference`, no FE code) of a rotor under the
branched core model at ``Kc = KC_TRUE``, with a hidden effect written in the reference's own
terms (:mod:`rotor_id.reference.mechanisms`, ``from_rotor``'s rotational layer, or a changed
drawing passed through :func:`~rotor_id.reference.from_rotor`), never through a candidate's
modifier. The diagnosis gets only the nominal drawing and the noisy data.

Truth forms (:data:`FORMS`; the strength ``s`` is each form's own scalar, :class:`TruthForm`):

=======================  ==========  ========================================================  ======================
form                     category    truth (reference terms)                                   expected cause
=======================  ==========  ========================================================  ======================
end_body_left/right      mechanism   rigid hub of s x the rotor's mass at that shaft end,       end_mass_<side>
                                     radius 2 x the end's shaft radius, as long as its radius:
                                     diametral inertia m R^2/3 about its CG, CG at the end
overhung_end_body_left   mechanism   the same hub with its CG R/2 beyond the left end           end_mass_left
loose_middle             mechanism   layer stiffness 0 over a centred zone of s x L_CH, the     contact_profile
                                     rest x 1/(1-s) (total Kc kept)
loose_ends               mechanism   contact lost over s/2 x L_CH at each end plate             contact_profile
loose_left_end           mechanism   contact lost over s x L_CH from the left end plate         contact_profile
stiff_ends               mechanism   step profile: end zones (20 % each) x (1 + s), the middle   contact_profile
                                     x (1 - 2 s / 3), total Kc kept (smooth-profile family)
interface_rotation       mechanism   from_rotor's rotational layer, Kr = s N m/rad              interface_rotation
core_shear               mechanism   every core span's kappa G A x 1/(1 + s)                    core_shear
core_mass                mechanism   core beam mass and rotary inertia x (1 + s) (rings kept)   core_mass
shaft_modulus            mechanism   shaft E and G x (1 + s) everywhere (with_shaft_modulus)    shaft_modulus
shaft_diameter_left/...  geometry    drawing: shaft segments left (right) of the core, outer    shaft_diameter_<side>
                                     diameter x (1 + s)
core_position            geometry    drawing: core, rings and seat shifted right by s x L_CH    core_position
core_length              geometry    drawing: core and seat longer by s x L_CH about the        core_length
                                     centre, mass kept (the neighbours shorter)
ring_mass                geometry    drawing: both rings' mass x (1 + s)                        ring_mass
shaft_flaw               outside     EI and kappa G A x (1 - s) over 2 % of the shaft at the    unexplained
                                     middle of the left outer segment (a groove, a crack)
sleeve                   outside     a steel sleeve of wall s x the shaft diameter shrunk on    unexplained
                                     over [0.04, 0.12] x L (a bearing seat), its section added
=======================  ==========  ========================================================  ======================

Magnitudes: ``"near"`` and ``"above"`` the detection limit, per rotor and form, from
:data:`STRENGTHS` (found by benchmarks/find_detection_limits.py, see there). Noise: frequencies
``NOISE`` x f (given as ``std_hz``), shapes at ``N_STATIONS`` stations with ``SHAPE_NOISE`` x the
largest amplitude (given as ``amplitude_std``).
"""

from __future__ import annotations

import functools
import zlib
from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

import numpy as np

from rotor_id.geometry import Rotor, annulus_area_m2, annulus_second_moment_m4
from rotor_id.io import load_rotor
from rotor_id.io.modes_csv import MeasuredModes
from rotor_id.io.shapes_csv import MeasuredShapes
from rotor_id.paper.tables import rotors_dir
from rotor_id.reference import Beam, ReferenceRotor, from_rotor
from rotor_id.reference.mechanisms import (with_core_beam, with_end_body, with_layer_factor, with_shaft_flaw,
                                           with_shaft_modulus, with_sleeve)
from rotor_id.synthetic import synthesize

__all__ = ["KC_TRUE", "N_MODES", "NOISE", "SHAPE_NOISE", "N_STATIONS", "DEFAULT_ROTORS", "CATEGORIES",
           "TruthForm", "FORMS", "PAIRS", "SPURIOUS_WITH", "STRENGTHS", "CAPPED", "TARGET_RATIOS", "DiagnosisCase",
           "rotor", "station_positions_m", "truth", "truth_data", "with_spurious", "with_spurious_shapes",
           "make_cases", "single_case", "diagnosis_model"]

# ------------------------------------------------------------------ settings
KC_TRUE = 3.0e10  # N/m, the truth's link stiffness (branched core)
N_MODES = 4
NOISE = 0.003  # relative std of the frequencies, given to diagnose as std_hz
SHAPE_NOISE = 0.02  # std of the shape amplitudes, x the largest amplitude (normalised to 1); given as amplitude_std
N_STATIONS = 9  # accelerometer stations, evenly from 5 % to 95 % of the shaft length
#: A station closer than this (fraction of the shaft length) to a nominal core face is refused: there the
#: measured "surface" deflection switches between the core's and the shaft's (with 2 %..98 %, 225IIP has
#: stations at 0.38 L and 0.62 L, on its core faces to 1e-16 m: which beam is read is a rounding accident).
STATION_FACE_CLEARANCE = 0.005
#: Unlike each other: 70 kg on 0.8 m (aluminium cage), 141 kg 4-pole with a long core (core/shaft
#: length 0.37), 828 kg and 1890 kg on 2.2 and 3.2 m (copper cage).
DEFAULT_ROTORS = ("225IIP", "250IVP", "400IIP", "560IIP")
CATEGORIES = ("mechanism", "pair", "spurious+mechanism", "geometry", "outside", "clean")
#: Hub of an end body: radius / the end's shaft radius, and its length / its radius.
HUB_RADIUS_RATIO, HUB_LENGTH_RATIO = 2.0, 1.0
#: Outside-library effects: the flaw's length (fraction of the shaft) and the sleeve's extent (fractions of it).
FLAW_LENGTH_FRACTION = 0.02
SLEEVE_FROM, SLEEVE_TO = 0.04, 0.12
#: The stiff-ends step profile: each end zone's length, a fraction of the stack.
STEP_END_FRACTION = 0.2


@functools.lru_cache(maxsize=None)
def rotor(name: str) -> Rotor:
    """The bundled rotor ``name`` (measurements/rotors/<name>.toml)."""
    return load_rotor(rotors_dir() / f"{name}.toml")


def station_positions_m(rot: Rotor) -> np.ndarray:
    """The ``N_STATIONS`` accelerometer positions along the shaft, m (none at a core face, see above)."""
    x = np.linspace(0.05, 0.95, N_STATIONS) * rot.shaft_length_m
    if rot.core is not None:
        gap = min(abs(x - face).min() for face in (rot.core.start_m, rot.core.end_m))
        if gap < STATION_FACE_CLEARANCE * rot.shaft_length_m:
            raise ValueError(f"rotor {rot.name!r}: a station lies {gap:.2e} m from a core face; choose other stations")
    return x


# ---------------------------------------------------------- drawing changes
def _outside_core(rot: Rotor, side: str) -> list[int]:
    """Indices of the segments wholly on ``side`` of the core."""
    edges, core = rot.segment_edges_m, rot.core
    if side == "left":
        return [i for i in range(len(rot.segments)) if edges[i + 1] <= core.start_m + 1e-9]
    return [i for i in range(len(rot.segments)) if edges[i] >= core.end_m - 1e-9]


def _scaled_diameters(rot: Rotor, side: str, factor: float) -> Rotor:
    segs = list(rot.segments)
    for i in _outside_core(rot, side):
        segs[i] = replace(segs[i], outer_diameter_m=segs[i].outer_diameter_m * factor)
    return replace(rot, segments=tuple(segs))


def _moved_faces(rot: Rotor, left_m: float, right_m: float) -> Rotor:
    """The core's faces moved by ``left_m`` and ``right_m`` (positive: towards x = L), with the seat steps
    at the faces (segment edges within 1e-9 m of a face) and the rings; the core's mass kept."""
    edges, core = rot.segment_edges_m, rot.core
    lengths = [s.length_m for s in rot.segments]
    for face, move in ((core.start_m, left_m), (core.end_m, right_m)):
        at = [i for i in range(1, len(edges) - 1) if abs(edges[i] - face) < 1e-9]
        for i in at:  # edge i lies between segments i-1 and i
            lengths[i - 1] += move
            lengths[i] -= move
    segs = tuple(replace(s, length_m=n) for s, n in zip(rot.segments, lengths))
    new_core = replace(core, start_m=core.start_m + left_m, length_m=core.length_m + right_m - left_m)
    return replace(rot, segments=segs, core=new_core)


def _scaled_rings(rot: Rotor, factor: float) -> Rotor:
    return replace(rot, rings=tuple(replace(r, mass_kg=r.mass_kg * factor) for r in rot.rings))


# ------------------------------------------------------- reference effects
def _hub(rot: Rotor, side: str, fraction: float) -> tuple[float, float, float]:
    """(mass kg, diametral inertia about its CG kg m^2, radius m) of the end hub."""
    seg = rot.segments[0] if side == "left" else rot.segments[-1]
    radius = HUB_RADIUS_RATIO * 0.5 * seg.outer_diameter_m
    m, length = fraction * rot.total_mass_kg, HUB_LENGTH_RATIO * radius
    return m, m * (3 * radius**2 + length**2) / 12.0, radius


def _end_body(side: str, overhung: bool):
    def effect(ref: ReferenceRotor, rot: Rotor, s: float) -> ReferenceRotor:
        m, i_cg, radius = _hub(rot, side, s)
        return with_end_body(ref, side=side, mass_kg=m, diametral_inertia_kg_m2=i_cg,
                             overhang_m=0.5 * HUB_LENGTH_RATIO * radius if overhung else 0.0)
    return effect


def _end_body_values(side: str, overhung: bool):
    def values(rot: Rotor, s: float) -> dict[str, float]:
        m, i_cg, radius = _hub(rot, side, s)
        e = 0.5 * HUB_LENGTH_RATIO * radius if overhung else 0.0
        return {f"end_mass_{side}_kg": m, f"end_mass_{side}_inertia_kg_m2": i_cg + m * e * e}
    return values


def _lost_zones(kind: str, lost: float) -> tuple[tuple[float, float], ...]:
    """Zones (stack fractions) where the contact is lost."""
    if kind == "loose_middle":
        return ((0.5 - lost / 2, 0.5 + lost / 2),)
    if kind == "loose_ends":
        return ((0.0, lost / 2), (1.0 - lost / 2, 1.0))
    if kind == "loose_left_end":
        return ((0.0, lost),)
    raise ValueError(kind)


def _loose(kind: str):
    def effect(ref: ReferenceRotor, rot: Rotor, s: float) -> ReferenceRotor:
        a, length = rot.core.start_m, rot.core.length_m
        out = with_layer_factor(ref, a, a + length, 1.0 / (1.0 - s))  # the total Kc kept
        for lo, hi in _lost_zones(kind, s):
            if hi > lo:  # s = 0: no zone
                out = with_layer_factor(out, a + lo * length, a + hi * length, 0.0)
        return out
    return effect


def _stiff_ends(ref: ReferenceRotor, rot: Rotor, s: float) -> ReferenceRotor:
    """A step profile: the end zones (STEP_END_FRACTION of the stack each) x (1 + s), the middle lowered to keep the
    total Kc (the former tests/test_discrepancy.py truth at s = 1: ends 2x, middle 1/3x)."""
    a, b, end = rot.core.start_m, rot.core.end_m, STEP_END_FRACTION * rot.core.length_m
    middle = 1.0 - 2.0 * STEP_END_FRACTION * s / (1.0 - 2.0 * STEP_END_FRACTION)
    out = with_layer_factor(ref, a, a + end, 1.0 + s)
    out = with_layer_factor(out, b - end, b, 1.0 + s)
    return with_layer_factor(out, a + end, b - end, middle)


def _loose_values(kind: str):
    centre = {"loose_middle": 0.5, "loose_ends": 0.0, "loose_left_end": None}[kind]

    def values(rot: Rotor, s: float) -> dict[str, float]:
        return {"contact_lost_fraction": s, "contact_lost_centre": s / 2 if centre is None else centre,
                "contact_profile_a": 0.0, "Kc": KC_TRUE}
    return values


def _flaw(ref: ReferenceRotor, rot: Rotor, s: float) -> ReferenceRotor:
    seg0 = rot.segments[0].length_m
    half = 0.5 * FLAW_LENGTH_FRACTION * rot.shaft_length_m
    return with_shaft_flaw(ref, x_start_m=0.5 * seg0 - half, x_end_m=0.5 * seg0 + half, stiffness_factor=1.0 - s)


def _sleeve(ref: ReferenceRotor, rot: Rotor, s: float) -> ReferenceRotor:
    """A steel sleeve on the left end: bore = the shaft's diameter there, wall s x that diameter.
    Its shear stiffness uses kappa = 0.5 (a thin ring); its section simply adds to the shaft's."""
    if s == 0.0:
        return ref
    d_in = rot.segment_at(SLEEVE_FROM * rot.shaft_length_m).outer_diameter_m
    d_out = d_in * (1.0 + 2.0 * s)
    mat = rot.material
    area, inertia = annulus_area_m2(d_out, d_in), annulus_second_moment_m4(d_out, d_in)
    sleeve = Beam(mat.youngs_modulus_pa * inertia, 0.5 * mat.shear_modulus_pa * area,
                  mat.density_kg_m3 * area, mat.density_kg_m3 * inertia)
    return with_sleeve(ref, x_start_m=SLEEVE_FROM * rot.shaft_length_m, x_end_m=SLEEVE_TO * rot.shaft_length_m,
                       sleeve=sleeve)


# ------------------------------------------------------------------ forms
@dataclass(frozen=True)
class TruthForm:
    """One hidden effect of strength ``s`` (a dimensionless scalar, 0 = none), in the truth's terms.

    ``drawing(rotor, s)`` changes the drawing the truth is built from (geometry errors);
    ``kr(rotor, s)`` is a rotational layer's total stiffness (N m/rad) for ``from_rotor``;
    ``effect(reference, rotor, s)`` changes the reference description. ``values(rotor, s)``
    gives the truth's magnitude in the expected candidate's parameters (SI), where a clear
    mapping exists; ``mapping`` says how. ``max_strength`` bounds the search for the limits.
    """

    name: str
    category: str
    cause: str
    max_strength: float
    mapping: str
    values: Callable[[Rotor, float], dict[str, float]] = lambda rot, s: {}
    drawing: Callable[[Rotor, float], Rotor] | None = None
    kr: Callable[[Rotor, float], float] | None = None
    effect: Callable[[ReferenceRotor, Rotor, float], ReferenceRotor] | None = None


def _forms() -> dict[str, TruthForm]:
    out = [
        *(TruthForm(f"end_body_{side}", "mechanism", f"end_mass_{side}", 0.3,
                    "mass exact; inertia about the end = the hub's about its CG", _end_body_values(side, False),
                    effect=_end_body(side, False)) for side in ("left", "right")),
        TruthForm("overhung_end_body_left", "mechanism", "end_mass_left", 0.3,
                  "mass exact; inertia I_cg + m e^2 about the end (the candidate lacks the coupling m e)",
                  _end_body_values("left", True), effect=_end_body("left", True)),
        *(TruthForm(kind, "mechanism", "contact_profile", 0.8,
                    "contact_lost_fraction = s, centre of the lost zone (stack wrapped), a = 0, Kc the total",
                    _loose_values(kind), effect=_loose(kind)) for kind in ("loose_middle", "loose_ends", "loose_left_end")),
        TruthForm("stiff_ends", "mechanism", "contact_profile", 1.4,
                  "no exact mapping (a step, not the candidate's quadratic): contact_profile_a > 0 expected",
                  effect=_stiff_ends),
        TruthForm("interface_rotation", "mechanism", "interface_rotation", 1e12, "Kr = s (N m/rad)",
                  lambda rot, s: {"Kr": s}, kr=lambda rot, s: s),
        TruthForm("core_shear", "mechanism", "core_shear", 1e4, "core_shear_factor = 1/(1+s)",
                  lambda rot, s: {"core_shear_factor": 1.0 / (1.0 + s)},
                  effect=lambda ref, rot, s: with_core_beam(ref, shear=1.0 / (1.0 + s))),
        TruthForm("core_mass", "mechanism", "core_mass", 0.4, "core_mass_factor = 1 + s",
                  lambda rot, s: {"core_mass_factor": 1.0 + s},
                  effect=lambda ref, rot, s: with_core_beam(ref, mass=1.0 + s)),
        TruthForm("shaft_modulus", "mechanism", "shaft_modulus", 0.3, "shaft_modulus_factor = 1 + s (E and G)",
                  lambda rot, s: {"shaft_modulus_factor": 1.0 + s},
                  effect=lambda ref, rot, s: with_shaft_modulus(ref, 1.0 + s)),
        *(TruthForm(f"shaft_diameter_{side}", "geometry", f"shaft_diameter_{side}", 0.15,
                    f"shaft_diameter_factor_{side} = 1 + s", (lambda side: lambda rot, s: {f"shaft_diameter_factor_{side}": 1.0 + s})(side),
                    drawing=(lambda side: lambda rot, s: _scaled_diameters(rot, side, 1.0 + s))(side))
          for side in ("left", "right")),
        TruthForm("core_position", "geometry", "core_position", 0.25, "core_offset_m = s L_CH",
                  lambda rot, s: {"core_offset_m": s * rot.core.length_m},
                  drawing=lambda rot, s: _moved_faces(rot, s * rot.core.length_m, s * rot.core.length_m)),
        TruthForm("core_length", "geometry", "core_length", 0.4, "core_length_factor = 1 + s",
                  lambda rot, s: {"core_length_factor": 1.0 + s},
                  drawing=lambda rot, s: _moved_faces(rot, -0.5 * s * rot.core.length_m, 0.5 * s * rot.core.length_m)),
        TruthForm("ring_mass", "geometry", "ring_mass", 1.5, "ring_mass_factor = 1 + s",
                  lambda rot, s: {"ring_mass_factor": 1.0 + s}, drawing=lambda rot, s: _scaled_rings(rot, 1.0 + s)),
        TruthForm("shaft_flaw", "outside", "unexplained", 0.95, "none (outside the library): stiffness x (1 - s)",
                  effect=_flaw),
        TruthForm("sleeve", "outside", "unexplained", 0.5, "none (outside the library): sleeve wall s x d",
                  effect=_sleeve),
    ]
    return {f.name: f for f in out}


FORMS: dict[str, TruthForm] = _forms()
#: Two mechanisms together (each at its "above" strength).
PAIRS = (("end_body_left", "core_shear"), ("loose_middle", "core_mass"), ("shaft_modulus", "end_body_right"))
#: A spurious frequency together with these mechanisms (each at "above").
SPURIOUS_WITH = ("core_mass", "end_body_left")


def truth(rot: Rotor, effects: Sequence[tuple[str, float]] = ()) -> ReferenceRotor:
    """The exact reference of ``rot`` (branched, Kc = KC_TRUE) with the forms ``effects`` ((name, s), ...) hidden."""
    drawing, kr, forms = rot, 0.0, [(FORMS[n], s) for n, s in effects]
    for f, s in forms:
        if f.drawing is not None:
            drawing = f.drawing(drawing, s)
        if f.kr is not None:
            kr += f.kr(rot, s)
    ref = from_rotor(drawing, "branched", KC_TRUE, interface_rotation_n_m_rad=kr)
    for f, s in forms:
        if f.effect is not None:
            ref = f.effect(ref, rot, s)
    return ref


def truth_data(rot: Rotor, ref: ReferenceRotor, *, seed: int | None, noise: bool = True,
               shapes: bool = True) -> tuple[MeasuredModes, MeasuredShapes | None]:
    """Measured frequencies (std_hz = NOISE x f) and shapes (amplitude_std = SHAPE_NOISE) of the truth ``ref``.

    ``noise=False``: the noise-free values with the same stated std (for the detection limits).
    """
    data = synthesize(rot, "branched", n_modes=N_MODES, relative_noise=NOISE if noise else 0.0, seed=seed,
                      truth=ref, positions_m=station_positions_m(rot) if shapes else None,
                      shape_noise=SHAPE_NOISE if noise else 0.0)
    modes = data.modes if noise else replace(data.modes, std_hz=NOISE * data.exact_hz)
    sh = data.shapes
    if sh is not None:
        sh = replace(sh, amplitude_std=tuple(np.full(a.size, SHAPE_NOISE) for a in sh.amplitudes))
    return modes, sh


def with_spurious(data: MeasuredModes, after: int, seed: int) -> tuple[MeasuredModes, int]:
    """Insert a frequency between modes ``after`` and ``after + 1``; relabel 1..n+1; return its label.

    The frequency is drawn uniformly in the middle 30 % of the gap (seeded); its std is NOISE x f.
    """
    f = np.asarray(data.frequencies_hz)
    rng = np.random.default_rng(seed)
    lo, hi = f[after - 1], f[after]
    f_new = lo + (0.35 + 0.3 * rng.random()) * (hi - lo)
    freqs = np.insert(f, after, f_new)
    std = np.insert(np.asarray(data.std_hz), after, NOISE * f_new)
    label = after + 1
    return MeasuredModes(rotor=data.rotor, labels=tuple(range(1, len(freqs) + 1)), frequencies_hz=freqs,
                         std_hz=std, source=data.source + " + spurious"), label


def with_spurious_shapes(shapes: MeasuredShapes, label: int) -> MeasuredShapes:
    """``shapes`` relabelled after a spurious frequency was inserted as ``label`` (it gets no shape rows)."""
    return replace(shapes, labels=tuple(k + 1 if k >= label else k for k in shapes.labels),
                   source=(shapes.source or "") + " + spurious (no shape rows)")


# ------------------------------------------------------------------ cases
@dataclass(frozen=True, eq=False)
class DiagnosisCase:
    """One generated diagnosis problem and its right answer.

    ``causes``: the expected causes (``("unexplained",)`` outside the library, ``()`` clean; a
    pair in :data:`PAIRS` order; ``("spurious_mode", cause)`` with a spurious frequency).
    ``magnitude``: ``"near"``/``"above"`` the detection limit, ``None`` for clean cases.
    ``truth_values``: the truth's magnitude in the expected candidates' parameters (SI), empty
    where no clear mapping exists; ``mapping`` says how they were obtained.
    ``forms``: ((form name, strength s), ...) hidden in the truth. ``spurious_label``: the
    inserted frequency's label, else ``None``. ``seed``: the case's own noise seed (from the
    ``make_cases`` seed and the case's name). ``measured``/``shapes``: what ``diagnose`` gets.
    """

    name: str
    rotor: str
    category: str
    causes: tuple[str, ...]
    magnitude: str | None
    truth_values: dict[str, float]
    mapping: str
    forms: tuple[tuple[str, float], ...]
    spurious_label: int | None
    seed: int
    measured: MeasuredModes
    shapes: MeasuredShapes | None = field(default=None)


def _case_seed(rot: Rotor, tag: str, magnitude: str | None, seed: int) -> int:
    """A noise seed of its own for each case (stable across runs), so that no two cases share a noise draw."""
    return seed * 1_000_003 + zlib.crc32(f"{rot.name}/{tag}/{magnitude}".encode()) % 1_000_000


def _case(rot: Rotor, *, category: str, forms: tuple[tuple[str, float], ...], magnitude: str | None, seed: int,
          shapes: bool, spurious_after: int | None = None) -> DiagnosisCase:
    tag = ("spurious+" if spurious_after is not None else "") + ("+".join(n for n, _ in forms) or "clean")
    seed = _case_seed(rot, tag, magnitude, seed)
    measured, sh = truth_data(rot, truth(rot, forms), seed=seed, shapes=shapes)
    label = None
    if spurious_after is not None:
        measured, label = with_spurious(measured, spurious_after, seed)
        sh = None if sh is None else with_spurious_shapes(sh, label)
    causes = tuple(FORMS[n].cause for n, _ in forms)
    values: dict[str, float] = {}
    for n, s in forms:
        values.update(FORMS[n].values(rot, s))
    causes = (("spurious_mode",) if label else ()) + causes
    return DiagnosisCase(
        name=f"{rot.name}/{tag}/{magnitude or '-'}/{seed}", rotor=rot.name,
        category=category, causes=causes, magnitude=magnitude, truth_values=values,
        mapping="; ".join(FORMS[n].mapping for n, _ in forms), forms=forms, spurious_label=label, seed=seed,
        measured=measured, shapes=sh)


def _strength(name: str, form: str, magnitude: str) -> float | None:
    """The stored strength of ``form`` on rotor ``name`` at ``magnitude`` ("limit", "near", "above"; None: none)."""
    if name not in STRENGTHS or form not in STRENGTHS[name]:
        raise KeyError(f"no detection limit stored for rotor {name!r}, form {form!r}: run "
                       f"benchmarks/find_detection_limits.py (rotors stored: {', '.join(STRENGTHS)})")
    return dict(zip(TARGET_RATIOS, STRENGTHS[name][form]))[magnitude]


def single_case(rotor_name: str, form: str, magnitude: str, *, seed: int = 1, shapes: bool = True) -> DiagnosisCase:
    """The case of :func:`make_cases` with ``form`` alone at ``magnitude`` on ``rotor_name`` for ``seed`` (the same
    truth, noise draw and name), built alone: one reference truth instead of the whole set's."""
    strength = _strength(rotor_name, form, magnitude)
    if strength is None:
        raise KeyError(f"{form!r} has no {magnitude!r} strength on {rotor_name}")
    return _case(rotor(rotor_name), category=FORMS[form].category, forms=((form, strength),), magnitude=magnitude,
                 seed=seed, shapes=shapes)


def make_cases(*, rotors: Sequence[str] = DEFAULT_ROTORS, seeds: Sequence[int] = (1,), shapes: bool = True,
               n_clean: int = 2) -> list[DiagnosisCase]:
    """Every case for each rotor and seed: each single form at "near" and "above", the pairs and
    the spurious+mechanism cases at "above", and ``n_clean`` clean cases (seeds 1000 + 100 seed + k).

    Per rotor and seed (4 modes, 9 stations): 18 forms x 2 magnitudes (a form with no stored
    strength on a rotor, e.g. ring_mass on 250IVP, is left out), 3 pairs, 2 spurious+mechanism,
    ``n_clean`` clean. ``shapes=False``: frequencies only (the strengths stay those found with shapes).
    """
    out: list[DiagnosisCase] = []
    for name in rotors:
        rot = rotor(name)
        for seed in seeds:
            for form in FORMS.values():
                for mag in ("near", "above"):
                    s = _strength(name, form.name, mag)
                    if s is not None:
                        out.append(_case(rot, category=form.category, forms=((form.name, s),), magnitude=mag,
                                         seed=seed, shapes=shapes))
            for pair in PAIRS:
                forms = tuple((n, _strength(name, n, "above")) for n in pair)
                if all(s is not None for _, s in forms):
                    out.append(_case(rot, category="pair", forms=forms, magnitude="above", seed=seed, shapes=shapes))
            for n in SPURIOUS_WITH:
                out.append(_case(rot, category="spurious+mechanism", forms=((n, _strength(name, n, "above")),),
                                 magnitude="above", seed=seed, shapes=shapes, spurious_after=2))
            for k in range(n_clean):
                out.append(_case(rot, category="clean", forms=(), magnitude=None, seed=1000 + 100 * seed + k,
                                 shapes=shapes))
    return out


#: The noise-free base fit's chi2 at the limit, "near" and "above", as multiples of the 95 % chi-square quantile.
TARGET_RATIOS = {"limit": 1.0, "near": 1.5, "above": 10.0}

# ------------------------------------------------------------- limits
#: rotor -> form -> (limit, near, above) strengths s (None: not reached within the form's max_strength,
#: the form then has no case at that magnitude on that rotor; an "above" not reached is kept at max_strength,
#: listed in CAPPED, where chi2 there is >= 5 x the quantile, else None: ring_mass on 400IIP (4.69 x) and
#: 560IIP (3.35 x), stiff_ends on 225IIP (2.72 x), 400IIP (2.73 x) and 560IIP (4.75 x)).
#: Found by benchmarks/find_detection_limits.py: s where the branched base fit (fit_rotor, scipy, diagnosis mesh MESH_REFINEMENT = 2) to the
#: NOISE-FREE truth data (4 frequencies with std 0.3 % f, 9-station shapes with amplitude_std 0.02)
#: reaches chi2 = TARGET_RATIOS x chi2.ppf(0.95, dof) (dof = 35: 4 + 36 rows - 1 - 4 scales).
#: Seen there: on these mirror-symmetric rotors the one-sided forms (an end body, one end loose, a
#: diameter on one side, the core shifted) are found mostly by the shapes at tiny strengths (e.g. 225IIP:
#: contact lost over 0.5 % of the stack at one end, chi2 49.5 of which 49.4 from the shapes, the
#: frequencies moving < 0.04 %): the asymmetry mixes the close modes 3 and 4 (2495 and 2612 Hz).
STRENGTHS: dict[str, dict[str, tuple[float | None, float | None, float | None]]] = {
    '225IIP': {
        'stiff_ends': (1.112, 1.233, None),
        'end_body_left': (0.0003859, 0.0004797, 0.001456),
        'end_body_right': (0.0003859, 0.0004797, 0.001456),
        'overhung_end_body_left': (0.0002002, 0.0002479, 0.000741),
        'loose_middle': (0.3981, 0.4517, 0.7835),
        'loose_ends': (0.2099, 0.2548, 0.6078),
        'loose_left_end': (0.00491, 0.00607, 0.01675),
        'interface_rotation': (12340000.0, 16780000.0, 273600000.0),
        'core_shear': (3.382, 4.049, 9.051),
        'core_mass': (0.09658, 0.1187, 0.3279),
        'shaft_modulus': (0.04624, 0.05672, 0.1675),
        'shaft_diameter_left': (0.01226, 0.01504, 0.04396),
        'shaft_diameter_right': (0.01226, 0.01504, 0.04396),
        'core_position': (0.002579, 0.0032, 0.009197),
        'core_length': (0.09059, 0.1159, 0.347),
        'ring_mass': (0.6135, 0.7552, 1.5),
        'shaft_flaw': (0.1105, 0.1352, 0.3163),
        'sleeve': (0.04322, 0.05295, 0.1171),
    },
    '250IVP': {
        'stiff_ends': (1.069, 1.167, 1.4),
        'end_body_left': (0.0001889, 0.0002329, 0.0007126),
        'end_body_right': (0.0001889, 0.0002329, 0.0007126),
        'overhung_end_body_left': (9.653e-05, 0.00012, 0.0003674),
        'loose_middle': (0.3611, 0.398, 0.5736),
        'loose_ends': (0.1116, 0.1335, 0.2898),
        'loose_left_end': (0.002944, 0.003602, 0.01054),
        'interface_rotation': (11710000.0, 15000000.0, 73940000.0),
        'core_shear': (3.665, 4.29, 7.26),
        'core_mass': (0.1249, 0.1544, 0.4),
        'shaft_modulus': (0.05976, 0.07312, 0.1993),
        'shaft_diameter_left': (0.0163, 0.02, 0.05919),
        'shaft_diameter_right': (0.0163, 0.02, 0.05919),
        'core_position': (0.001451, 0.001795, 0.00525),
        'core_length': (0.05989, 0.07329, 0.1888),
        'ring_mass': (None, None, None),
        'shaft_flaw': (0.1016, 0.1244, 0.3001),
        'sleeve': (0.02536, 0.03264, 0.1244),
    },
    '400IIP': {
        'stiff_ends': (1.111, 1.232, None),
        'end_body_left': (0.001089, 0.001353, 0.004037),
        'end_body_right': (0.001089, 0.001353, 0.004037),
        'overhung_end_body_left': (0.0006219, 0.0007725, 0.002294),
        'loose_middle': (0.3992, 0.449, 0.7766),
        'loose_ends': (0.1902, 0.2307, 0.5752),
        'loose_left_end': (0.014, 0.01715, 0.04602),
        'interface_rotation': (190100000.0, 279000000.0, 12030000000.0),
        'core_shear': (3.613, 4.445, 11.12),
        'core_mass': (0.1163, 0.1428, 0.3913),
        'shaft_modulus': (0.03676, 0.04505, 0.1266),
        'shaft_diameter_left': (0.02411, 0.02956, 0.08314),
        'shaft_diameter_right': (0.02411, 0.02956, 0.08314),
        'core_position': (0.006638, 0.008229, 0.02427),
        'core_length': (0.05741, 0.07216, 0.2223),
        'ring_mass': (0.6651, 0.8177, None),
        'shaft_flaw': (0.2539, 0.2977, 0.5622),
        'sleeve': (0.0419, 0.05148, 0.1431),
    },
    '560IIP': {
        'stiff_ends': (1.003, 1.117, None),
        'end_body_left': (0.0009994, 0.001244, 0.003801),
        'end_body_right': (0.0009994, 0.001244, 0.003801),
        'overhung_end_body_left': (0.0006031, 0.0007502, 0.002279),
        'loose_middle': (0.3516, 0.3936, 0.627),
        'loose_ends': (0.1765, 0.2024, 0.4577),
        'loose_left_end': (0.01176, 0.01434, 0.03947),
        'interface_rotation': (328900000.0, 477200000.0, 19830000000.0),
        'core_shear': (3.491, 4.334, 13.35),
        'core_mass': (0.1125, 0.1382, 0.3806),
        'shaft_modulus': (0.04817, 0.05932, 0.1644),
        'shaft_diameter_left': (0.02602, 0.0319, 0.09063),
        'shaft_diameter_right': (0.02602, 0.0319, 0.09063),
        'core_position': (0.005662, 0.006977, 0.02062),
        'core_length': (0.06721, 0.08255, 0.2196),
        'ring_mass': (0.7912, 0.9746, None),
        'shaft_flaw': (0.2459, 0.2891, 0.5518),
        'sleeve': (0.03978, 0.05001, 0.1448),
    },
}
CAPPED: dict[str, dict[str, str]] = {
    '225IIP': {'ring_mass': 'above at max_strength: chi2 = 5.39 x q95'},
    '250IVP': {'core_mass': 'above at max_strength: chi2 = 7.80 x q95',
               'stiff_ends': 'above at max_strength: chi2 = 5.43 x q95'},
}


def diagnosis_model(rot: Rotor):
    """The branched base model on the mesh ``diagnose`` uses (:func:`rotor_id.discrepancy.diagnose.diagnosis_options`)."""
    from rotor_id.discrepancy.diagnose import diagnosis_options
    from rotor_id.models import build_model

    return build_model(rot, "branched", diagnosis_options(rot, None))
