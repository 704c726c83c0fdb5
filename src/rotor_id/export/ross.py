"""A calibrated rotor as a ROSS rotor (``ross-rotordynamics``), saved in ROSS's own file format.

ROSS is an optional dependency: ``pip install -e '.[ross]'`` in the clone (there is no
release to install by name). It is imported only when a function here needs it, without the
REFPROP notices its dependencies print (:func:`import_ross`); without it they raise
:class:`~rotor_id.errors.ModelError` naming the extra.

ROSS's modal analysis of an exported (free-free) rotor needs ``run_modal(..., sparse=False)``:
its default sparse eigensolver, asked for the lowest modes of a rotor with rigid-body modes at
zero, returns wrong elastic frequencies (:func:`lateral_frequencies_hz` uses the dense one).

What is built (from :func:`~rotor_id.export.plan.rotordynamic_plan`, on the FE
model's own mesh):

- one ``ShaftElement`` per beam element, with a material of its own
  (``rotor_id_<beam>_<k>``) so that its ``EI``, ``kappa G A``, ``rho A`` and
  ``rho I`` are the FE model's (for the shaft, the thickened shaft and the full
  core section these are the real diameters and materials); the unbranched
  model's core beam is a second ``ShaftElement`` on the same station (ROSS adds
  superposed elements that share ``n``);
- for ``branched``, a ``CoAxialRotor``: the shaft, then the core as a second
  shaft on nodes at the same positions, joined by ``BearingElement`` links
  (``n`` on the shaft, ``n_link`` on the core) carrying the lumped layer
  stiffness in both lateral planes and, as an assumption to keep the core from
  floating axially, the same stiffness axially (``kzz``);
- rings, discs and the equivalent model's lumped core remainder as
  ``DiskElement`` (mass, diametral and polar inertia about their node).

ROSS's ``Rotor.load`` rebuilds every saved rotor as a plain ``Rotor``; the
two-shaft ``CoAxialRotor`` needs :func:`load_ross`, which reads the same file
with ROSS's own element readers.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
import tempfile
import types
import warnings
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from ..errors import InputError, ModelError
from ..io.atomic import write_file
from ..models.base import FEModel
from .plan import BeamSection, RotordynamicPlan, rotordynamic_plan

__all__ = [
    "ROSS_EXTRA",
    "ROSS_SUFFIXES",
    "import_ross",
    "to_ross",
    "ross_rotor",
    "save_ross",
    "export_ross",
    "load_ross",
    "with_bearings",
    "lateral_frequencies_hz",
    "undamped_at_rest",
]

ROSS_EXTRA = "ross"
ROSS_SUFFIXES = (".toml", ".json")


#: Python warnings ROSS's dependencies give on import when REFPROP (a licensed fluid library) is absent.
_REFPROP_WARNING = r"(?s).*REFPROP"


@contextmanager
def _quiet_import() -> Iterator[Any]:
    """File descriptors 1 and 2 into a temporary file meanwhile, and the REFPROP warning off.

    ROSS imports ccp, which loads CoolProp (a C library) and looks for REFPROP: without it,
    lines such as "ERROR: Could not load REFPROP (librefprop.so) ..." are printed from C and
    Python on every import, though nothing of ROSS the export uses needs REFPROP. They are caught
    at the file-descriptor level (C output bypasses ``sys.stdout``) and dropped; yields the file,
    for a caller that wants to show it on a failed import.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    saved = (os.dup(1), os.dup(2))
    with tempfile.TemporaryFile() as sink, warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=_REFPROP_WARNING)
        try:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            yield sink
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            for fd, copy in zip((1, 2), saved):
                os.dup2(copy, fd)
                os.close(copy)


#: Modules ROSS 2.3 imports at its top level (``ross.seals``) but uses only inside the seal models'
#: methods, which the export never calls: ccp (compressor gas states), which loads CoolProp, about
#: 3.3 s of ROSS's 6.9 s import measured (``python -X importtime -c "import ross"``, 2 cores).
DEFERRED_MODULES = ("ccp",)


class _DeferredModule(types.ModuleType):
    """Stands in ``sys.modules`` for a module not imported yet; the first attribute asked of it imports
    the real module (replacing the stand-in there) and every attribute is then the real one's.

    ``import ccp`` in ROSS's seal modules binds the stand-in; a seal model that computes a gas state
    (``ccp.State``) imports ccp then, as it would have at ROSS's import, with its REFPROP notices quieted
    in the same way (:func:`_quiet_import`).
    """

    def __getattr__(self, name: str) -> Any:  # only for attributes the stand-in lacks
        real = sys.modules.get(self.__name__)
        if real is self or real is None:
            sys.modules.pop(self.__name__, None)
            try:
                with _quiet_import():
                    real = importlib.import_module(self.__name__)
            except ImportError as err:
                sys.modules[self.__name__] = self  # tried again on the next attribute
                raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}: it could not be imported ({err})") from err
        return getattr(real, name)


def _defer(name: str) -> _DeferredModule | None:
    """A stand-in for module ``name`` put in ``sys.modules`` (None: imported already, or not installed)."""
    if name in sys.modules:
        return None
    spec = importlib.util.find_spec(name)
    if spec is None:
        return None
    stand_in = _DeferredModule(name)
    stand_in.__spec__ = spec  # what the import system reads of a module in sys.modules (not executed)
    sys.modules[name] = stand_in
    return stand_in


def import_ross() -> Any:
    """The ``ross`` module, imported without its dependencies' REFPROP notices (:func:`_quiet_import`)
    and with :data:`DEFERRED_MODULES` imported only when first used (:class:`_DeferredModule`);
    a :class:`ModelError` naming the extra when it is not installed."""
    loaded = sys.modules.get("ross")
    if loaded is not None:
        return loaded
    stand_ins = [m for m in map(_defer, DEFERRED_MODULES) if m is not None]
    try:
        with _quiet_import():
            import ross  # noqa: PLC0415 - optional, heavy
    except ImportError as err:
        for m in stand_ins:  # leave sys.modules as it was
            if sys.modules.get(m.__name__) is m:
                del sys.modules[m.__name__]
        raise ModelError(
            f"exporting to ROSS needs the optional dependency ross-rotordynamics ({err}): "
            f"pip install -e '.[{ROSS_EXTRA}]' in the rotor_id clone"
        ) from None
    return ross


def _materials(rs: Any, sections: tuple[BeamSection, ...]) -> list[Any]:
    """One ROSS material per distinct (E, G, rho) of a beam, named ``rotor_id_<group>_<k>``."""
    made: dict[tuple[float, float, float], Any] = {}
    out = []
    for s in sections:
        key = (round(s.youngs_modulus_pa, 3), round(s.shear_modulus_pa, 3), round(s.density_kg_m3, 9))
        if key not in made:
            made[key] = rs.Material(
                name=f"rotor_id_{s.group}_{len(made)}", rho=s.density_kg_m3, E=s.youngs_modulus_pa, G_s=s.shear_modulus_pa
            )
        out.append(made[key])
    return out


def _shaft_elements(rs: Any, sections: tuple[BeamSection, ...], shear_formula: str) -> list[Any]:
    return [
        rs.ShaftElement(
            L=s.length_m,
            idl=s.inner_diameter_m,
            odl=s.outer_diameter_m,
            material=mat,
            n=s.node,
            shear_effects=True,
            rotary_inertia=True,
            gyroscopic=True,
            shear_method_calc=shear_formula,
        )
        for s, mat in zip(sections, _materials(rs, sections))
    ]


def to_ross(plan: RotordynamicPlan) -> Any:
    """The plan as a ``ross.Rotor`` (one beam) or ``ross.CoAxialRotor`` (shaft and core)."""
    rs = import_ross()
    shafts = [_shaft_elements(rs, sections, plan.shear_formula) for sections in plan.shafts]
    disks = [rs.DiskElement(n=m.node, m=m.mass_kg, Id=m.diametral_inertia_kg_m2, Ip=m.polar_inertia_kg_m2) for m in plan.masses]
    links = [
        rs.BearingElement(n=k.node, n_link=k.linked_node, kxx=k.stiffness_n_m, kyy=k.stiffness_n_m, kzz=k.stiffness_n_m, cxx=0.0)
        for k in plan.links
    ]
    tag = f"{plan.rotor_name} {plan.model_name}"
    if len(shafts) == 1:
        if links:
            raise ModelError("a single-beam model with links has no ROSS counterpart here")
        return rs.Rotor(shafts[0], disk_elements=disks, bearing_elements=[], tag=tag)
    return rs.CoAxialRotor(shafts, disk_elements=disks, bearing_elements=links, tag=tag)


def ross_rotor(model: FEModel, values: Any = None) -> Any:
    """The built model at ``values`` (``None``: its defaults) as a ROSS rotor."""
    return to_ross(rotordynamic_plan(model, values))


def _check_target(path: Path, overwrite: bool) -> None:
    """A ROSS file suffix, and no file there unless ``overwrite`` (an :class:`InputError` naming the file)."""
    if path.suffix.lower() not in ROSS_SUFFIXES:
        raise InputError(f"ROSS writes {' or '.join(ROSS_SUFFIXES)} files: name the output so", file=str(path))
    if path.exists() and not overwrite:
        raise InputError("the file exists already; pass overwrite=True to replace it", file=str(path))


def save_ross(rotor: Any, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """``rotor.save`` into a temporary folder, then moved into ``path`` whole (:func:`~rotor_id.io.atomic.write_file`)."""
    path = Path(path)
    _check_target(path, overwrite)
    with tempfile.TemporaryDirectory(prefix=".ross-export-") as tmp:
        staged = Path(tmp) / f"rotor{path.suffix.lower()}"
        rotor.save(staged)
        data = staged.read_bytes()
    return write_file(path, data, overwrite=overwrite)


def export_ross(model: FEModel, values: Any, path: str | os.PathLike[str], *, overwrite: bool = False) -> RotordynamicPlan:
    """Build the ROSS rotor of ``model`` at ``values`` and save it at ``path``; returns the plan (its notes say what was approximated).

    The target is checked first: a refused file (suffix, or existing without ``overwrite``) costs no ROSS build.
    """
    _check_target(Path(path), overwrite)
    plan = rotordynamic_plan(model, values)
    save_ross(to_ross(plan), path, overwrite=overwrite)
    return plan


def load_ross(path: str | os.PathLike[str]) -> Any:
    """A saved export as a ROSS rotor: ``ross.Rotor.load`` for one beam, a ``CoAxialRotor`` for shaft and core.

    The file is read with ROSS's own readers (``ross.utils.load_data`` and each
    element class's ``read_toml_data``); shafts are told apart by a gap in the
    element numbering (ROSS numbers a second shaft's first node past the first
    shaft's last).
    """
    rs = import_ross()
    from ross.utils import load_data  # noqa: PLC0415

    path = Path(path)
    data = load_data(path)
    shaft_keys = [k for k in data if k.startswith("ShaftElement_")]
    if not shaft_keys:
        raise InputError("holds no ROSS shaft element", file=str(path))
    links = [k for k in data if k.startswith("BearingElement_") and data[k].get("n_link") is not None]
    if not links:
        return rs.Rotor.load(path)
    shaft = sorted((rs.ShaftElement.read_toml_data(dict(data[k])) for k in shaft_keys), key=lambda e: e.n)
    shafts: list[list[Any]] = [[shaft[0]]]
    for el in shaft[1:]:
        if el.n > shafts[-1][-1].n + 1:
            shafts.append([])
        shafts[-1].append(el)
    disks = [rs.DiskElement.read_toml_data(dict(data[k])) for k in data if k.startswith("DiskElement_")]
    bearings = [rs.BearingElement.read_toml_data(dict(data[k])) for k in data if k.startswith("BearingElement_")]
    for element in (*disks, *bearings, *shaft):
        element.tag = None  # CoAxialRotor numbers them afresh
    return rs.CoAxialRotor(shafts, disk_elements=disks, bearing_elements=bearings, **data.get("parameters", {}))


def with_bearings(rotor: Any, bearings: list[Any]) -> Any:
    """The same ROSS rotor (``Rotor`` or ``CoAxialRotor``) with ``bearings`` added to its elements.

    The export is free-free; bearings are the rotordynamic design's choice.
    """
    rs = import_ross()
    kept = list(rotor.bearing_elements) + list(bearings)
    if hasattr(rotor, "shafts"):  # a CoAxialRotor keeps its shafts apart
        return rs.CoAxialRotor([list(s) for s in rotor.shafts], disk_elements=list(rotor.disk_elements), bearing_elements=kept)
    return rs.Rotor(list(rotor.shaft_elements), disk_elements=list(rotor.disk_elements), bearing_elements=kept)


#: Eigenvalues asked of ROSS's ``run_modal`` (two per mode): 30 modes hold the lowest lateral
#: ones with the axial and torsional ones among them; asking for all is some 20 times slower.
ROSS_NUM_MODES = 60
#: Modes below this are rigid-body modes (ROSS returns a free-free rotor's at about zero), Hz.
RIGID_BELOW_HZ = 1.0


def lateral_fraction(vector: Any, n_dof_per_node: int = 6) -> float:
    """Share of a ROSS eigenvector's squared magnitude in the lateral DOFs (x, y, alpha, beta of each node)."""
    import numpy as np  # noqa: PLC0415

    v = np.abs(np.asarray(vector)) ** 2
    return float(v.reshape(-1, n_dof_per_node)[:, [0, 1, 3, 4]].sum() / v.sum())


def undamped_at_rest(rotor: Any, speed_rad_s: float = 0.0) -> bool:
    """Whether ROSS's state-space eigenvalues of ``rotor`` at ``speed_rad_s`` are ``+-i w`` with ``w^2`` those of
    ``K v = w^2 M v``: at zero speed (no gyroscopic term), no damping, ``K`` and ``M`` symmetric (the export's
    free-free rotor; bearings with damping or cross-coupled stiffness are not)."""
    import numpy as np  # noqa: PLC0415

    if speed_rad_s != 0.0 or np.any(np.asarray(rotor.C(0.0)) != 0.0):
        return False
    return all(np.abs(a - a.T).max() <= 1e-12 * np.abs(a).max() for a in (np.asarray(rotor.K(0.0)), np.asarray(rotor.M(0.0))))


def _eigenpairs(rotor: Any, speed_rad_s: float) -> tuple[Any, Any]:
    """The ``ROSS_NUM_MODES // 2`` lowest natural frequencies (rad/s, above ROSS's 0.1 rad/s rigid-body filter)
    and their displacement eigenvectors (columns, ``rotor.ndof`` rows), as ``run_modal(..., sparse=False)`` has them.

    An undamped rotor at rest (:func:`undamped_at_rest`) by the symmetric generalised solve of ROSS's ``K`` and ``M``
    (about ten times faster than the state-space one); otherwise ROSS's own dense state-space solve
    (``Rotor._eigen`` of ROSS 2.3.0, the version the extra pins) with ``wn`` as ``run_modal`` computes it.
    """
    import numpy as np  # noqa: PLC0415
    import scipy.linalg as la  # noqa: PLC0415

    n = ROSS_NUM_MODES // 2
    if undamped_at_rest(rotor, speed_rad_s):
        try:
            w2, vectors = la.eigh(np.asarray(rotor.K(0.0)), np.asarray(rotor.M(0.0)))
        except la.LinAlgError:  # M not positive definite: the state-space solve below
            pass
        else:
            w = np.sqrt(np.clip(w2, 0.0, None))
            keep = np.flatnonzero(w > 0.1)[:n]  # _eigen's filter of |lambda| (rad/s)
            return w[keep], vectors[:, keep]
    evalues, evectors = rotor._eigen(speed_rad_s, num_modes=ROSS_NUM_MODES, sparse=False)
    return np.absolute(evalues)[:n], evectors[: rotor.ndof, :n]


def lateral_frequencies_hz(rotor: Any, n_modes: int = 4, *, speed_rad_s: float = 0.0) -> Any:
    """The lowest ``n_modes`` distinct lateral natural frequencies of a ROSS rotor, by a dense eigen-solve of ROSS's matrices (Hz).

    The eigenpairs ``run_modal(..., sparse=False)`` takes (:func:`_eigenpairs`): ROSS's dense
    eigensolver, since its default sparse one gives wrong frequencies on a free-free rotor (its
    rigid-body modes at zero); call ROSS the same way yourself. For the undamped rotor at rest
    (the export as written) the same frequencies come from ROSS's ``K`` and ``M`` by the symmetric
    solve, 0.08 s against ROSS's state-space 0.95 s on 400IIP branched (408 DOFs, measured); the
    ``ModalResults`` that ``run_modal`` would wrap them in are not built: building them JIT-compiles
    ROSS's orbit code (numba) in every new process, about 30 s on a loaded 2-core machine, for
    mode-shape plots this function never draws.

    A mode is lateral when most of its eigenvector lies in the lateral DOFs (ROSS's own
    ``mode_type`` counts entries above a fixed level and misnames torsional modes on fine
    meshes); modes below :data:`RIGID_BELOW_HZ` are rigid-body modes; at zero speed each
    bending mode appears twice (two planes) and is counted once. Shape (<= n_modes,).
    """
    import numpy as np  # noqa: PLC0415

    wn, vectors = _eigenpairs(rotor, speed_rad_s)
    out: list[float] = []
    for k, w in enumerate(wn):
        f = float(w) / (2.0 * np.pi)
        if f < RIGID_BELOW_HZ or lateral_fraction(vectors[:, k]) < 0.5:
            continue
        if out and abs(f / out[-1] - 1.0) < 1e-6:
            continue
        out.append(f)
    return np.array(out[:n_modes])
