"""The warm-started solve against the dense LAPACK solve (the independent reference)."""

import numpy as np
import pytest

from rotor_id.fit.search import XTOL
from rotor_id.io import load_rotor
from rotor_id.modal.eigen import solve_modes
from rotor_id.modal.warm import inertia_below, refine_modes
from rotor_id.models import build_model
from rotor_id.paper.tables import rotor_file_stem, rotors_dir


@pytest.mark.parametrize("model_name,start,value", [("unbranched", 2.146e10, 2.133e10), ("branched", 1e15, 7.8e12),
                                                    ("branched", 5.7e10, 5.25e10), ("equivalent", 0.42, 0.37)])
def test_warm_solve_matches_the_dense_solve(model_name, start, value):
    model = build_model(load_rotor(rotors_dir() / f"{rotor_file_stem('250IVP')}.toml"), model_name)
    warm = refine_modes(model, [value], solve_modes(model, [start], 4))
    cold = solve_modes(model, [value], 4)
    assert warm is not None
    np.testing.assert_allclose(warm.eigenvalues, cold.eigenvalues, rtol=1e-10)
    np.testing.assert_allclose(warm.shapes, cold.shapes, atol=1e-7 * np.abs(cold.shapes).max())


def test_a_start_far_away_is_refused_not_wrong():
    """From E_core = 1e12 to 6.25e9 the iteration converges to other modes: the inertia count refuses it."""
    model = build_model(load_rotor(rotors_dir() / f"{rotor_file_stem('250IVP')}.toml"), "unbranched")
    assert refine_modes(model, [6.25e9], solve_modes(model, [1.025e12], 4)) is None


def test_inertia_counts_negative_eigenvalues():
    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.standard_normal((30, 30)))
    a = q @ np.diag(np.linspace(-5.0, 9.0, 30)) @ q.T
    assert inertia_below(a) == int(np.sum(np.linspace(-5.0, 9.0, 30) < 0))


@pytest.mark.parametrize("model_name", ["equivalent", "unbranched", "branched"])
def test_fits_with_warm_solves_agree_with_fits_solving_every_point_from_scratch(model_name, monkeypatch):
    """The paper's 250IVP data: the same values (within the search's convergence, XTOL of the range in
    the fit variable: the two runs evaluate slightly different points), intervals and flags; at
    least two of the fit's solves done warm."""
    import rotor_id.fit.evaluation as evaluation
    from rotor_id.fit import fit_rotor
    from rotor_id.io import load_modes
    from rotor_id.paper.tables import modes_table3_path

    model = build_model(load_rotor(rotors_dir() / f"{rotor_file_stem('250IVP')}.toml"), model_name)
    data = load_modes(modes_table3_path())["250IVP"]
    accepted = []
    real = evaluation.refine_modes
    monkeypatch.setattr(evaluation, "refine_modes", lambda *a: accepted.append(1) or real(*a))
    # the stated noise: the warm starts are the subject, not the error budget (six fits' solves per fit)
    warm = fit_rotor(model, data, noise_model="measured")
    n_warm = len(accepted)
    monkeypatch.setattr(evaluation.ModalEvaluator, "_warm_start", lambda self, key: None)  # never warm
    cold = fit_rotor(model, data, noise_model="measured")
    assert n_warm >= 2 and len(accepted) == n_warm
    spec = model.parameters[0]
    to_u = (lambda v: np.log10(v)) if spec.log_scale else (lambda v: np.asarray(v))
    span = float(to_u(spec.upper) - to_u(spec.lower))
    assert abs(float(to_u(warm.values[0]) - to_u(cold.values[0]))) <= 10 * XTOL * span
    np.testing.assert_allclose(warm.stderr, cold.stderr, rtol=1e-6)
    np.testing.assert_allclose(warm.model_hz, cold.model_hz, rtol=1e-8)
    assert warm.flags == cold.flags
