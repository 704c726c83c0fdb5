"""rotor_id: model updating and system identification of electrical-machine rotors.

Data flow, each layer importing only the ones before it: ``geometry`` (a
validated :class:`Rotor`, SI units) -> ``measured`` (what was measured on a
rotor as the fits consume it: frequencies, mode shapes, impact-test FRFs) ->
``io`` (the exchange formats into rotors and ``measured``'s classes; the
atomic writer and the JSON conversion) -> ``fe`` (elements, mesh, assembly) -> ``models`` (the
laminated-core FE models, differentiable in CasADi, and their extensions) -> ``modal``
(free-free eigen-solve, exact sensitivities, MAC, the physical ceiling; impact-test FRFs to modes) -> ``budget`` (each measured frequency's error budget:
measurement, repeatability, discretisation, model form, geometry) -> ``fit`` (one engine behind the per-rotor
fit, the joint calibration and their batches; parameters by name) ->
``discrepancy`` (what the base model misses) -> ``plan`` (planning a hammer test: stations, driving
point, band) -> ``report`` (text of result
objects) and ``plots`` (figures) -> ``paper`` (the paper's tables, the rotor
reconstructions, the study and ``reproduce``) -> ``fleet`` (calibration
across a product line, predictions for untested rotors) -> ``export`` (a
model as plain sections and masses, and as a ROSS rotor) -> ``cli`` (the
``rotor-id`` command). Beside the chain: ``reference`` (an exact, mesh-free solver built
from ``geometry`` alone, the FE models' independent check), ``synthetic``
(test data from it), ``parallel`` (every loop over independent cases, on any
``concurrent.futures`` executor), ``errors`` (one exception hierarchy) and
``value_paths`` (one rotor value by its dotted path), ``geometry_prior`` (a rotor's uncertain
geometry as nuisances with normal priors) and ``parameter`` (the parameter: the
model's spec with its fit-variable transform, the user's ``Parameters``, the fit's vector).
Imported on use only, against the flow (``tests/test_layers.py`` lists each and refuses a new
one): ``fit_report()`` (``report``). See ``docs/architecture.md``.
"""
from ._lazy import lazy_exports
from .errors import ImplausibleValueWarning, InputError, ModelError, RotorIdError, SolverError

__version__ = "0.1.0"

#: Exports loaded on first use (module ``__getattr__``), so that ``import rotor_id`` and
#: ``rotor-id --version`` do not import NumPy: name -> its module.
_LAZY = {**{name: "geometry" for name in ("Material", "ShaftSegment", "Core", "Ring", "Disc", "Rotor")},
         **{name: "models.spec" for name in ("ModelSpec", "ModelCache")},
         **{name: "models.options" for name in ("ModelOptions",)},
         **{name: "fit.options" for name in ("FitOptions",)}}


__getattr__, __dir__ = lazy_exports(__name__, globals(), _LAZY)

__all__ = [
    "__version__",
    "RotorIdError",
    "InputError",
    "ModelError",
    "SolverError",
    "ImplausibleValueWarning",
    "Material",
    "ShaftSegment",
    "Core",
    "Ring",
    "Disc",
    "Rotor",
    "ModelSpec",
    "ModelCache",
    "ModelOptions",
    "FitOptions",
]
