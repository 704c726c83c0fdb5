"""Mode shapes in the one-rotor likelihood, and pairing that follows the modes through a crossing.

Measured data from :func:`rotor_id.synthetic.synthesize` with its default truth, the exact
mesh-free reference solver (no FE code: no inverse crime); shapes are the reference's surface
deflection at 9 stations with Gaussian noise of ``SHAPE_NOISE`` x the largest amplitude (stated),
frequencies with ``RELATIVE_NOISE`` x f. The truth's value is used only to judge the fit.

The rotor is 225IIP with the branched model (symmetric: its modes 3 and 4 cross at
Kc ~ ``CROSSING_KC``). Figures are printed: run with ``-s``.

The fits are on the stated noise (``noise_model="measured"``): the shapes' part of the likelihood
and the pairing are the subject, not the error budget (tests/test_budget*.py), which costs about
six fits per fit.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np
import pytest
import scipy.stats

from rotor_id.fit import fit_rotor
from rotor_id.io import load_rotor
from rotor_id.models import build_model
from rotor_id.synthetic import synthesize

ROTOR_DIR = Path(__file__).resolve().parent.parent / "measurements" / "rotors"
ROTOR = "225IIP"
#: Where the branched model's modes 3 and 4 cross on 225IIP (issue 8: Kc ~ 1.577e10 N/m).
CROSSING_KC = 1.577e10
#: A truth well below the crossing, the model default (start, 5.1e10) above it: a pairing decided
#: at the start swaps modes 3 and 4 (seen: by-MAC-at-the-start landed at Kc = 1.1e9 with chi2 ~ 6800).
BELOW_KC = 3e9
RELATIVE_NOISE = 0.005
SHAPE_NOISE = 0.02
STATIONS = tuple(np.linspace(0.02, 0.98, 9))
#: |value - truth| allowed: Z_MAX standard errors plus the default mesh's bias in Kc (noise-free
#: fits measured -0.33 % at 3e9 with shapes, -0.35 % without; tests/test_fit_single.py states up to
#: -2.5 % at 3e10, so 5 % as there).
Z_MAX = 3.0
BIAS_REL = 0.05
CHI2_QUANTILES = (0.001, 0.999)


@functools.lru_cache(maxsize=None)
def _rotor():
    return load_rotor(ROTOR_DIR / f"{ROTOR}.toml")


@functools.lru_cache(maxsize=None)
def _model():
    return build_model(_rotor(), "branched")


def _data(kc: float, seed: int):
    x = [s * _rotor().shaft_length_m for s in STATIONS]
    return synthesize(_rotor(), "branched", {"Kc": kc}, n_modes=4, relative_noise=RELATIVE_NOISE, seed=seed,
                      positions_m=x, shape_noise=SHAPE_NOISE)


def _with_std(shapes, std: float):
    return dataclasses.replace(shapes, amplitude_std=tuple(np.full(a.size, std) for a in shapes.amplitudes))


def _recovered(result, truth: float) -> bool:
    return abs(result.value - truth) <= Z_MAX * result.stderr[0] + BIAS_REL * truth


def _show(tag, r, truth):
    print(f"\n{tag}: Kc/truth = {r.value / truth:.4f}, se/truth = {r.stderr[0] / truth:.4f}, "
          f"chi2 f/s = {r.chi2_frequencies:.2f}/{r.chi2_shapes}, dof {r.dof}, pairing {r.pairing.model_modes}, "
          f"basis {r.shape_sigma_basis}, flags {r.flags}")


def test_estimated_sigma_fit_recovers_a_truth_below_the_crossing_from_a_start_above_it():
    data = _data(BELOW_KC, seed=0)
    freq = fit_rotor(_model(), data.modes, per_mode=False, noise_model="measured")
    both = fit_rotor(_model(), data.modes, data.shapes, per_mode=False, noise_model="measured")
    _show("frequencies only", freq, BELOW_KC)
    _show("with shapes (estimated sigma)", both, BELOW_KC)
    assert both.uses_shapes and not freq.uses_shapes
    assert both.shape_sigma_basis == "estimated_at_frequency_fit" and freq.shape_sigma_basis is None
    assert both.pairing.model_modes == (0, 1, 2, 3)  # re-paired by MAC at every point, not at the start
    assert _recovered(both, BELOW_KC)
    # the shapes add information: the interval shrinks (the stations see Kc through the core's deflection)
    assert both.stderr[0] < freq.stderr[0]
    assert both.chi2 == pytest.approx(both.chi2_frequencies + both.chi2_shapes, rel=1e-12)
    n_stations = sum(a.size for a in data.shapes.amplitudes)
    assert both.dof == 4 + n_stations - 1 - 4  # frequencies + stations - Kc - one scale per mode
    assert all(m is not None and 0.99 < m <= 1.0 for m in both.mac)
    assert freq.mac == (None,) * 4 and freq.chi2_shapes is None
    d = both.to_dict()
    assert d["uses_shapes"] is True and d["chi2_shapes"] == pytest.approx(both.chi2_shapes)
    assert len(d["mac"]) == 4 and d["shape_sigma_basis"] == "estimated_at_frequency_fit"


def test_given_amplitude_std_weights_the_shapes_by_it():
    """With the stated noise as amplitude_std the shape chi-square is chi2(dof) distributed (a test
    that a wrong sigma or a wrong model shape, e.g. the shaft's inside the core, would fail)."""
    truth = BELOW_KC
    data = _data(truth, seed=1)
    shapes = _with_std(data.shapes, SHAPE_NOISE)  # the amplitudes are scaled to a largest |a| of 1
    r = fit_rotor(_model(), data.modes, shapes, per_mode=False, noise_model="measured")
    _show("with shapes (amplitude_std given)", r, truth)
    assert r.shape_sigma_basis == "amplitude_std"
    assert _recovered(r, truth)
    dof_shapes = sum(a.size - 1 for a in shapes.amplitudes)
    lo, hi = scipy.stats.chi2.ppf(CHI2_QUANTILES, dof_shapes)
    assert lo < r.chi2_shapes < hi
    # a sigma ten times too large makes the shapes count for nothing: the frequency-only value returns
    loose = fit_rotor(_model(), data.modes, _with_std(data.shapes, 10 * SHAPE_NOISE), per_mode=False,
                      noise_model="measured")
    freq = fit_rotor(_model(), data.modes, per_mode=False, noise_model="measured")
    assert abs(loose.value - freq.value) < abs(r.value - freq.value) + 1e-3 * truth


@pytest.mark.parametrize("truth", [0.8 * CROSSING_KC, 1.25 * CROSSING_KC])
def test_mac_pairing_follows_the_crossing(truth):
    """Truths on both sides of the crossing: with shapes the MAC pairing at the optimum is the
    frequency order of the reference's modes, and the value is recovered."""
    data = _data(truth, seed=2)
    r = fit_rotor(_model(), data.modes, data.shapes, per_mode=False, noise_model="measured")
    _show(f"crossing side Kc = {truth:.3e}", r, truth)
    assert r.pairing.model_modes == (0, 1, 2, 3)
    assert _recovered(r, truth)
    assert min(r.mac) > 0.9


def test_close_modes_is_flagged_at_the_crossing_without_shapes_only():
    data = _data(CROSSING_KC, seed=3)
    by_order = fit_rotor(_model(), data.modes, per_mode=False, noise_model="measured")
    _show("at the crossing, by order", by_order, CROSSING_KC)
    assert "close_modes" in by_order.flags
    assert any("pairing by order cannot tell" in w for w in by_order.warnings)
    with_shapes = fit_rotor(_model(), data.modes, data.shapes, per_mode=False, noise_model="measured")
    _show("at the crossing, with shapes", with_shapes, CROSSING_KC)
    assert "close_modes" not in with_shapes.flags
    assert _recovered(with_shapes, CROSSING_KC)


def test_close_modes_is_not_flagged_away_from_the_crossing():
    data = _data(BELOW_KC, seed=4)
    r = fit_rotor(_model(), data.modes, per_mode=False, noise_model="measured")
    assert "close_modes" not in r.flags


def test_calibrate_with_shapes_stacks_each_rotors_blocks():
    from rotor_id.errors import InputError
    from rotor_id.fit import calibrate

    other = load_rotor(ROTOR_DIR / "560IIP.toml")
    rotors, models = [_rotor(), other], [_model(), build_model(other, "branched")]
    data = [synthesize(r, "branched", {"Kc": BELOW_KC}, n_modes=4, relative_noise=RELATIVE_NOISE, seed=10 + i,
                       positions_m=[s * r.shaft_length_m for s in STATIONS], shape_noise=SHAPE_NOISE)
            for i, r in enumerate(rotors)]
    shapes = [_with_std(data[0].shapes, SHAPE_NOISE), None]  # one rotor with given sigma, one without shapes
    r = calibrate(models, [d.modes for d in data], shapes=shapes, leave_one_out=False)
    print(f"\ncalibrate with shapes: Kc/truth {r.value / BELOW_KC:.4f}, se/truth {r.stderr / BELOW_KC:.4f}, "
          f"chi2 f/s {r.chi2_frequencies:.2f}/{r.chi2_shapes:.2f}, dof {r.dof}")
    assert r.uses_shapes and r.shape_sigma_basis == {"225IIP": "amplitude_std"}
    assert set(r.mac) == {"225IIP"} and min(r.mac["225IIP"]) > 0.99
    assert r.chi2 == pytest.approx(r.chi2_frequencies + r.chi2_shapes, rel=1e-12)
    assert r.dof == 8 + sum(a.size - 1 for a in data[0].shapes.amplitudes) - 1
    assert abs(r.value - BELOW_KC) <= Z_MAX * r.stderr + BIAS_REL * BELOW_KC
    with pytest.raises(InputError, match="lsq"):
        calibrate(models, [d.modes for d in data], "minimax", shapes=shapes, leave_one_out=False)


def test_joint_problem_jacobian_matches_central_differences():
    """The stacked frequency + shape Jacobian (MAC pairing at every point) against central differences."""
    from rotor_id.fit.evaluation import ModalEvaluator
    from rotor_id.fit.parameters import parameters_for
    from rotor_id.modal.shapes.pairing import MacTracker
    from rotor_id.fit.single import EXTRA_PAIRING_MODES, fit_problem

    data = _data(BELOW_KC, seed=5)
    ev = ModalEvaluator(_model(), 4 + EXTRA_PAIRING_MODES, ("Kc",), {})
    tracker = MacTracker(ev, data.modes, data.shapes)
    u = np.array([np.log10(BELOW_KC)])
    shapes = _with_std(data.shapes, SHAPE_NOISE)
    problem = fit_problem(_model(), data.modes, parameters_for(_model()), tracker.pairing(u), ev, shapes=shapes,
                          shape_sigma={lab: np.full(a.size, SHAPE_NOISE) for lab, a in zip(shapes.labels, shapes.amplitudes)},
                          pairer=tracker)
    h = 1e-5  # decades; the central difference's truncation error ~h^2, far under the tolerance
    fd = (problem.residual(u + h) - problem.residual(u - h)) / (2 * h)
    jac = problem.jacobian(u)[:, 0]
    assert problem.size == 4 + sum(a.size for a in shapes.amplitudes)
    np.testing.assert_allclose(jac, fd, rtol=1e-5, atol=1e-6 * np.max(np.abs(fd)))
