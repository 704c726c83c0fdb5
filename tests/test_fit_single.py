"""One rotor's fit (``rotor_id.fit.single.fit_rotor``) on synthetic hammer tests.

Every measured set comes from :func:`rotor_id.synthetic.synthesize` with its
default truth, the exact mesh-free reference solver (:mod:`rotor_id.reference`,
no FE code: no inverse crime); the truth's parameter value is used only to judge
the fit, never passed to it. The fitted FE model at its default mesh is biased
against that truth by its discretisation error (0.1 to 0.3 % in frequency, see
tests/test_reference_convergence.py); the bias in the parameter is measured and
stated below (noise-free fits), and the coverage test counts it.

Measured figures (noise-free bias, coverages, solver agreement) are printed:
run with ``-s`` (or ``-rP``) to see them.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.stats

from rotor_id.errors import InputError, ModelError
from rotor_id.fe.mesh import rotor_mesh
from rotor_id.fit import fit_rotor
from rotor_id.fit.evaluation import ModalEvaluator
from rotor_id.io import load_rotor
from rotor_id.io.modes_csv import MeasuredModes
from rotor_id.io.shapes_csv import MeasuredShapes
from rotor_id.models import build_model
from rotor_id.models.base import ModelAssembly, ModelOptions
from rotor_id.parameter import ParameterSpec
from rotor_id.models.common import add_discs, add_rings, add_shaft, core_beam, core_element_indices
from rotor_id.models.modifiers import NO_EXTENSIONS
from rotor_id.synthetic import synthesize

ROTOR_DIR = Path(__file__).resolve().parent.parent / "measurements" / "rotors"

#: Two rotors unlike each other: 225IIP (70 kg, short stubby core) and 560IIP (large, spaced core).
ROTORS = ("225IIP", "560IIP")
#: Truth values away from the models' defaults (pt 0.312, E_core 12e9 Pa, Kc 5.1e10 N/m).
TRUTH = {"equivalent": ("pt", 0.2), "unbranched": ("E_core", 8e9), "branched": ("Kc", 3e10)}
MODELS = tuple(TRUTH)
N_MODES = 4
#: Standard deviation of the synthetic frequency noise, fraction of the frequency.
RELATIVE_NOISE = 0.005
#: The seed of the single-draw tests (fixed, the first of the coverage seeds).
SEED = 0

#: |value - truth| allowed in units of the fit's own standard error (two-sided 0.27 % for pure noise).
Z_MAX = 3.0
#: The reduced chi-square must lie between these quantiles of chi2(dof)/dof (0.1 % each side).
CHI2_QUANTILES = (0.001, 0.999)
#: Noise-free bias allowed, relative to the truth: the fitted model's default-mesh discretisation
#: error against the exact reference (measured: pt +0.41 %, E_core -0.44 %, Kc -2.54 % on 225IIP;
#: +0.26 %, -0.23 %, -1.93 % on 560IIP). Kc is the most biased: the frequencies depend on it weakly.
MODEL_FORM_REL_TOL = {"equivalent": 0.02, "unbranched": 0.02, "branched": 0.05}

#: Coverage study: rotor and number of seeds (one built model reused across seeds). Measured on the
#: exact-reference truths, 40 seeds: coverage of the truth 0.950 (equivalent), 0.925 (unbranched),
#: 0.875 (branched: its bias is -0.49 sigma, expected coverage 0.922).
COVERAGE_ROTOR = "560IIP"
N_SEEDS = 40
#: With 40 seeds and a true coverage of 0.95, P(at most 33 of 40 covered) = 0.34 %, so
#: ">= 34/40 = 0.85" fails a calibrated interval once in ~300 runs and catches coverages
#: below ~0.8 more often than not.
COVERAGE_MIN = 0.85

#: The two solver paths must agree on the fitted value to this (relative).
SOLVER_REL_TOL = 1e-6
SOLVER_ROTOR = "250IVP"

#: Factor on every measured frequency that no parameter value within bounds can reach.
UNREACHABLE_FACTOR = 1.5

#: MAC pairing: accelerometer stations as fractions of the shaft length, and the least paired MAC.
STATIONS = tuple(np.linspace(0.02, 0.98, 9))
MAC_DIAG_MIN = 0.9

#: Per-mode values on nearly noise-free data: noise (fraction) and the frequency error allowed
#: to the fitted model against the truth (default mesh vs 4x finer; measured at most 0.23 %).
PER_MODE_NOISE = 1e-4
PER_MODE_FREQ_TOL = 0.004
#: The perturbed mode's frequency factor, and the least fraction of the linearised departure it must show.
PERTURBATION = 1.02
DEPARTURE_MIN_FRACTION = 0.5


# ------------------------------------------------------------------ helpers
@functools.lru_cache(maxsize=None)
def _rotor(name: str):
    return load_rotor(ROTOR_DIR / f"{name}.toml")


@functools.lru_cache(maxsize=None)
def _model(rotor_name: str, model_name: str):
    return build_model(_rotor(rotor_name), model_name)


def _fit(model, measured, shapes=None, **kwargs):
    """The fit on the stated noise (``noise_model="measured"``: exactly :func:`rotor_id.fit.single.fit_rotor`,
    whose recovery, coverage and chi-square this file tests). The error budget, the default sigma and about
    six fits' cost, is tested in tests/test_budget*.py; the input checks below go through the default."""
    return fit_rotor(model, measured, shapes, noise_model="measured", **kwargs)


def _synth(rotor_name: str, model_name: str, value: float, **kwargs):
    name = TRUTH[model_name][0]
    kwargs.setdefault("relative_noise", RELATIVE_NOISE)
    kwargs.setdefault("n_modes", N_MODES)
    return synthesize(_rotor(rotor_name), model_name, {name: value}, **kwargs)


def _scaled(modes: MeasuredModes, factor: float) -> MeasuredModes:
    std = None if modes.std_hz is None else modes.std_hz * factor
    return dataclasses.replace(modes, frequencies_hz=modes.frequencies_hz * factor, std_hz=std)


@functools.lru_cache(maxsize=None)
def _noise_free_value(rotor_name: str, model_name: str) -> float:
    """The value the fit converges to without noise (the estimator's own target)."""
    truth = TRUTH[model_name][1]
    data = _synth(rotor_name, model_name, truth, relative_noise=0.0)
    return _fit(_model(rotor_name, model_name), data.modes, per_mode=False).value


# ------------------------------------------------------------ 1. recovery
@pytest.mark.parametrize("rotor_name", ROTORS)
@pytest.mark.parametrize("model_name", MODELS)
def test_recovers_truth_within_interval(model_name, rotor_name):
    name, truth = TRUTH[model_name]
    model = _model(rotor_name, model_name)
    data = _synth(rotor_name, model_name, truth, seed=SEED)
    assert data.method == "exact"  # the truth is the reference solver, not an FE model
    result = _fit(model, data.modes, per_mode=False)
    lo, hi = result.ci95[0]
    z = (result.value - truth) / result.stderr[0]
    q_lo, q_hi = scipy.stats.chi2.ppf(CHI2_QUANTILES, result.dof) / result.dof
    biased = _noise_free_value(rotor_name, model_name)
    print(
        f"\n{rotor_name} {model_name}: {name} = {result.value:.5g} (truth {truth:.5g}), 95% [{lo:.5g}, {hi:.5g}], "
        f"z = {z:+.2f}, reduced chi2 = {result.reduced_chi2:.3f} (band {q_lo:.3f}..{q_hi:.2f}); "
        f"noise-free value {biased:.5g} ({biased / truth - 1:+.2%}, {(biased - truth) / result.stderr[0]:+.2f} sigma)"
    )
    assert result.parameter == name
    assert result.converged, result.status
    assert result.at_bound == (None,)
    assert result.uncertainty_basis == "data"
    assert result.dof == N_MODES - 1
    assert result.warnings == ()
    assert lo <= truth <= hi
    assert abs(z) <= Z_MAX
    assert q_lo <= result.reduced_chi2 <= q_hi
    assert abs(biased / truth - 1.0) <= MODEL_FORM_REL_TOL[model_name]


# ------------------------------------------------------------ 2. coverage
@pytest.mark.parametrize("model_name", MODELS)
def test_interval_coverage_over_seeds(model_name):
    name, truth = TRUTH[model_name]
    model = _model(COVERAGE_ROTOR, model_name)
    biased = _noise_free_value(COVERAGE_ROTOR, model_name)
    covers_truth = covers_target = 0
    stderrs, chi2s, dofs = [], [], []
    for seed in range(N_SEEDS):
        result = _fit(model, _synth(COVERAGE_ROTOR, model_name, truth, seed=seed).modes, per_mode=False)
        assert result.converged and result.at_bound == (None,), (seed, result.status)
        lo, hi = result.ci95[0]
        covers_truth += lo <= truth <= hi
        covers_target += lo <= biased <= hi
        stderrs.append(result.stderr[0])
        chi2s.append(result.chi2)
        dofs.append(result.dof)
    bias_sigma = (biased - truth) / float(np.median(stderrs))
    z = scipy.stats.norm.ppf(0.975)
    expected = scipy.stats.norm.cdf(z - bias_sigma) - scipy.stats.norm.cdf(-z - bias_sigma)
    print(
        f"\n{COVERAGE_ROTOR} {model_name}: coverage of the truth {covers_truth / N_SEEDS:.3f}, "
        f"of the noise-free value {covers_target / N_SEEDS:.3f} ({N_SEEDS} seeds); noise-free bias "
        f"{biased / truth - 1:+.2%} = {bias_sigma:+.2f} sigma, so expected coverage of the truth {expected:.3f}; "
        f"mean reduced chi2 {sum(chi2s) / sum(dofs):.3f}"
    )
    # the summed chi-square of independent seeds is chi2(sum of dof) if the stated noise is right
    q_lo, q_hi = scipy.stats.chi2.ppf(CHI2_QUANTILES, sum(dofs))
    assert q_lo <= sum(chi2s) <= q_hi
    assert covers_target / N_SEEDS >= COVERAGE_MIN
    assert covers_truth / N_SEEDS >= COVERAGE_MIN


# ------------------------------------------------------------ 3. solvers
@pytest.mark.parametrize("model_name", MODELS)
def test_scipy_and_ipopt_agree(model_name):
    name, truth = TRUTH[model_name]
    model = _model(SOLVER_ROTOR, model_name)
    data = _synth(SOLVER_ROTOR, model_name, truth, seed=SEED)
    a = _fit(model, data.modes, per_mode=False, solver="scipy")
    b = _fit(model, data.modes, per_mode=False, solver="ipopt")
    rel = abs(a.value / b.value - 1.0)
    print(
        f"\n{SOLVER_ROTOR} {model_name}: scipy {a.value:.10g} ({a.evaluations} solves), ipopt {b.value:.10g} "
        f"({b.evaluations} solves, {b.status}); relative difference {rel:.2e}"
    )
    assert (a.solver, b.solver) == ("scipy", "ipopt")
    assert a.converged and b.converged, (a.status, b.status)
    assert a.at_bound == b.at_bound == (None,)
    assert rel <= SOLVER_REL_TOL
    assert b.chi2 == pytest.approx(a.chi2, rel=SOLVER_REL_TOL)


# ------------------------------------------------------------ 4. bounds
@pytest.mark.parametrize("model_name", MODELS)
def test_unreachable_frequencies_put_value_on_upper_bound(model_name):
    name, truth = TRUTH[model_name]
    model = _model(ROTORS[0], model_name)
    data = _synth(ROTORS[0], model_name, truth, seed=SEED)
    result = _fit(model, _scaled(data.modes, UNREACHABLE_FACTOR), per_mode=False)
    spec = model.parameters[0]
    print(f"\n{model_name} x{UNREACHABLE_FACTOR}: {name} = {result.value:.6g} (upper bound {spec.upper:.6g})")
    assert result.at_bound == ("upper",)
    assert result.value == pytest.approx(spec.upper, rel=1e-6)
    assert any(f"{name} sits on its upper bound" in w and "the data do not bound it" in w for w in result.warnings)
    assert "ON UPPER BOUND" in result.fit_report()
    json.dumps(result.to_dict(), allow_nan=False)


def test_equivalent_model_on_very_stiff_core_sits_on_bound():
    """Data of a nearly rigid core (unbranched truth, E_core = 1e12 Pa): no pt within its mass limit reaches them."""
    rotor = _rotor(ROTORS[0])
    data = synthesize(rotor, "unbranched", {"E_core": 1e12}, n_modes=N_MODES, relative_noise=RELATIVE_NOISE, seed=SEED)
    result = _fit(_model(ROTORS[0], "equivalent"), data.modes, per_mode=False)
    assert result.at_bound == ("upper",)
    assert any("pt sits on its upper bound" in w and "the data do not bound it" in w for w in result.warnings)


def test_interior_fit_is_not_flagged():
    data = _synth(ROTORS[0], "unbranched", TRUTH["unbranched"][1], seed=SEED)
    result = _fit(_model(ROTORS[0], "unbranched"), data.modes, per_mode=False)
    assert result.at_bound == (None,)
    assert not any("bound" in w for w in result.warnings)


# ------------------------------------------------------------ 5. pairing
def _stations(rotor_name: str) -> list[float]:
    length = _rotor(rotor_name).shaft_length_m
    return [s * length for s in STATIONS]


@pytest.mark.parametrize("rotor_name", ROTORS)
def test_mac_pairing_with_shapes(rotor_name):
    model = _model(rotor_name, "branched")
    data = _synth(rotor_name, "branched", TRUTH["branched"][1], seed=SEED, positions_m=_stations(rotor_name))
    with_shapes = _fit(model, data.modes, data.shapes, per_mode=False)
    by_order = _fit(model, data.modes, per_mode=False)
    diag = np.diag(with_shapes.pairing.mac[:, :N_MODES])
    print(f"\n{rotor_name}: MAC diagonal {np.round(diag, 4).tolist()}")
    assert with_shapes.pairing.method == "mac"
    assert by_order.pairing.method == "order"
    assert with_shapes.pairing.model_modes == (0, 1, 2, 3)
    assert with_shapes.pairing.mac.shape[0] == N_MODES
    assert np.all(diag > MAC_DIAG_MIN)
    assert not with_shapes.pairing.ambiguous
    # the shapes now enter the residual: they move the value within the frequency-only interval
    assert with_shapes.uses_shapes and not by_order.uses_shapes
    assert abs(with_shapes.value - by_order.value) < 2.0 * by_order.stderr[0]


def test_mac_pairing_follows_shapes_when_labels_are_swapped():
    """The test's labels 2 and 3 name the model's modes 3 and 2 (frequencies and shapes swapped together)."""
    rotor_name = ROTORS[0]
    model = _model(rotor_name, "branched")
    data = _synth(rotor_name, "branched", TRUTH["branched"][1], seed=SEED, positions_m=_stations(rotor_name))
    perm = [0, 2, 1, 3]
    modes = dataclasses.replace(
        data.modes, frequencies_hz=data.modes.frequencies_hz[perm], std_hz=data.modes.std_hz[perm]
    )
    shapes = MeasuredShapes(
        rotor=data.shapes.rotor,
        labels=data.shapes.labels,
        positions_m=tuple(data.shapes.positions_m[i] for i in perm),
        amplitudes=tuple(data.shapes.amplitudes[i] for i in perm),
    )
    straight = _fit(model, data.modes, data.shapes, per_mode=False)
    swapped = _fit(model, modes, shapes, per_mode=False)
    by_order = _fit(model, modes, per_mode=False)
    print(f"\nswapped labels: by MAC {swapped.value:.5g} (reduced chi2 {swapped.reduced_chi2:.3g}), "
          f"by order {by_order.value:.5g} (reduced chi2 {by_order.reduced_chi2:.3g})")
    assert swapped.pairing.model_modes == (0, 2, 1, 3)
    # the same problem with its residuals in another order: equal to the search's convergence,
    # which stops on a promised chi-square decrease below FTOL x (1 + chi2), i.e. to about
    # sqrt(2 FTOL (1 + chi2)) ~ 1e-5 standard errors (measured here: 1.1e-7 relative in Kc)
    assert abs(swapped.value - straight.value) <= 1e-3 * straight.stderr[0]
    assert swapped.reduced_chi2 == pytest.approx(straight.reduced_chi2, rel=1e-9)
    # pairing the same data by label order instead is a gross misfit
    assert by_order.reduced_chi2 > 100 * swapped.reduced_chi2


def test_two_stations_make_pairing_ambiguous():
    """At the two shaft ends every bending mode is (1, 1) or (1, -1): MACs are all ~0 or ~1."""
    rotor_name = ROTORS[0]
    length = _rotor(rotor_name).shaft_length_m
    data = _synth(rotor_name, "branched", TRUTH["branched"][1], seed=SEED, positions_m=[0.0, length])
    result = _fit(_model(rotor_name, "branched"), data.modes, data.shapes, per_mode=False)
    assert result.pairing.method == "mac"
    assert result.pairing.ambiguous
    assert any("match within" in w for w in result.pairing.warnings)
    assert set(result.pairing.warnings) <= set(result.warnings)


# ------------------------------------------------------------ 6. per-mode values
@pytest.mark.parametrize("rotor_name", ROTORS)
@pytest.mark.parametrize("model_name", MODELS)
def test_per_mode_values(model_name, rotor_name):
    name, truth = TRUTH[model_name]
    model = _model(rotor_name, model_name)
    spec = model.parameters[0]
    data = _synth(rotor_name, model_name, truth, seed=SEED, relative_noise=PER_MODE_NOISE)
    result = _fit(model, data.modes)
    # tolerance of each mode's value in the fit variable: the frequency tolerance over the mode's sensitivity
    u_truth = spec.to_internal(truth)
    evaluator = ModalEvaluator(model, N_MODES)
    f = evaluator.frequencies([u_truth])
    dfdu = np.abs(evaluator.jacobian([u_truth])[:, 0])
    tol_u = (PER_MODE_FREQ_TOL + 3 * PER_MODE_NOISE) * f / dfdu
    assert all(len(v) == 1 for v in result.per_mode_values), result.per_mode_values
    u_modes = np.array([spec.to_internal(v[0]) for v in result.per_mode_values])
    print(f"\n{rotor_name} {model_name}: per-mode {name} / truth - 1 = "
          f"{np.round([v[0] / truth - 1 for v in result.per_mode_values], 4).tolist()}")
    assert np.all(np.abs(u_modes - u_truth) <= tol_u)
    assert result.per_mode_evaluations > 0
    lo, hi = result.per_mode_spread
    assert lo <= result.value <= hi

    # one mode off by 2 %: its value departs, the others' do not move
    k = 1
    freqs = data.modes.frequencies_hz.copy()
    freqs[k] *= PERTURBATION
    perturbed = _fit(model, dataclasses.replace(data.modes, frequencies_hz=freqs))
    u_pert = np.array([spec.to_internal(v[0]) for v in perturbed.per_mode_values])
    expected_shift = (PERTURBATION - 1.0) * f[k] / dfdu[k]
    print(f"    mode {k + 1} x{PERTURBATION}: per-mode {name} {result.per_mode_values[k][0]:.4g} -> "
          f"{perturbed.per_mode_values[k][0]:.4g}")
    assert abs(u_pert[k] - u_modes[k]) >= DEPARTURE_MIN_FRACTION * expected_shift
    assert abs(u_pert[k] - u_truth) > tol_u[k]
    others = [i for i in range(N_MODES) if i != k]
    np.testing.assert_allclose(u_pert[others], u_modes[others], rtol=0, atol=1e-8)


# ------------------------------------------------------------ 7. input validation
def _two_parameter_model(rotor):
    """The unbranched model with the core's two halves given separate moduli (E_left, E_right)."""
    options = ModelOptions()
    asm = ModelAssembly(rotor, options, rotor_mesh(rotor, options.element_length_m, options.extra_nodes_m))
    syms = [
        asm.add_parameter(ParameterSpec(n, "Pa", 1.2e10, 1e7, 1e12, log_scale=True)) for n in ("E_left", "E_right")
    ]
    add_shaft(asm, NO_EXTENSIONS.modifiers)
    x = asm.mesh.x_m
    elems = core_element_indices(asm)
    for i, e in enumerate(elems):
        sym = syms[0] if i < len(elems) // 2 else syms[1]
        asm.elements.append(core_beam(rotor, options, (e, e + 1), float(x[e + 1] - x[e]), sym))
    add_rings(asm, NO_EXTENSIONS.modifiers, asm.mesh.node_at)
    add_discs(asm)
    return asm.finish("two-halves", rotor.total_mass_kg, extensions=NO_EXTENSIONS)


def test_input_validation():
    rotor = _rotor(ROTORS[0])
    model = _model(ROTORS[0], "branched")
    data = _synth(ROTORS[0], "branched", TRUTH["branched"][1], seed=SEED)

    empty = MeasuredModes(rotor=rotor.name, labels=(), frequencies_hz=np.array([]))
    with pytest.raises(InputError, match="no measured frequencies"):
        fit_rotor(model, empty)

    two = _two_parameter_model(rotor)
    assert two.parameter_names == ("E_left", "E_right")
    one_mode = MeasuredModes(rotor=rotor.name, labels=(1,), frequencies_hz=data.modes.frequencies_hz[:1])
    with pytest.raises(InputError, match="cannot determine 2 parameters"):
        fit_rotor(two, one_mode)

    for name in ("shaft", "api684"):
        with pytest.raises(ModelError, match="no parameter to fit"):
            fit_rotor(build_model(rotor, name), data.modes)

    with pytest.raises(ValueError, match="solver must be one of"):
        fit_rotor(model, data.modes, solver="newton")


# ------------------------------------------------------------ 8. report and dict
def test_report_and_dict():
    name, truth = TRUTH["branched"]
    data = _synth(ROTORS[0], "branched", truth, seed=SEED)
    result = _fit(_model(ROTORS[0], "branched"), data.modes)
    text = result.fit_report()
    assert name in text
    assert "measured Hz" in text and "error %" in text
    for fm, e in zip(result.measured_hz, result.errors_pct):
        assert f"{fm:11.1f}".strip() in text and f"{e:+8.2f}".strip() in text
    assert result.status in text and f"converged: {result.converged}" in text

    d = result.to_dict()
    json.dumps(d, allow_nan=False)
    for key in ("model", "parameter", "value", "ci95", "frequencies_hz", "errors_pct",
                "mean_abs_error_pct", "evaluations", "converged"):
        assert key in d, key
    assert d["model"] == "branched"
    assert d["parameter"]["name"] == name
    assert d["value"] == result.value
    assert d["ci95"] == pytest.approx(list(result.ci95[0]))
    assert d["frequencies_hz"] == pytest.approx(list(result.model_hz))
    assert d["errors_pct"] == pytest.approx(list(result.errors_pct))
    assert d["mean_abs_error_pct"] == pytest.approx(float(np.mean(np.abs(result.errors_pct))))
    expected_errors = (result.model_hz - data.modes.frequencies_hz) / data.modes.frequencies_hz * 100
    np.testing.assert_allclose(result.errors_pct, expected_errors, rtol=1e-12)
    assert isinstance(d["evaluations"], int) and d["evaluations"] == result.evaluations > 0
    assert d["converged"] is True
    assert math.isfinite(d["value"])
