"""The fit engine itself (``rotor_id.fit.engine``): the one-variable search on closed forms, and blocks stacking.

The search is checked against minima known in closed form (polynomial residuals,
their stationary points from ``numpy.roots``); the shape block's Jacobian against
central finite differences of its own residual; the stacking against the count of
eigen-solves (one per model per point, whatever the number of blocks).
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest

from rotor_id.fit.blocks import FrequencyBlock, ShapeBlock
from rotor_id.fit.engine import FitProblem, minimise
from rotor_id.fit.search import XTOL, search_1d
from rotor_id.fit.evaluation import ModalEvaluator
from rotor_id.io import load_rotor
from rotor_id.io.shapes_csv import MeasuredShapes
from rotor_id.models import build_model

ROTOR = Path(__file__).resolve().parent.parent / "measurements" / "rotors" / "225IIP.toml"


def _double_well(u: float) -> tuple[np.ndarray, np.ndarray]:
    """r = (u^2 - 4, 0.3 (u - 0.5)): chi2 = (u^2-4)^2 + 0.09 (u-0.5)^2, two minima near -2 and +2."""
    return np.array([u * u - 4.0, 0.3 * (u - 0.5)]), np.array([2.0 * u, 0.3])


def _double_well_minima() -> np.ndarray:
    # d chi2/du / 2 = 2u (u^2 - 4) + 0.09 (u - 0.5) = 2u^3 - 7.91 u - 0.045
    roots = np.roots([2.0, 0.0, -7.91, -0.045])
    roots = np.sort(roots[np.isreal(roots)].real)
    return roots[[0, 2]]  # the outer two are minima, the middle one a maximum


def test_search_finds_both_minima_of_a_double_well():
    found, points = search_1d(_double_well, -3.0, 3.5, 0.3, xtol=XTOL * 6.5)
    u = np.sort([m for m, ok in found])
    assert all(ok for _, ok in found)
    np.testing.assert_allclose(u, _double_well_minima(), atol=1e-7)
    print(f"\ndouble well: {len(points)} evaluations, minima {u}")


def test_search_reports_a_minimum_on_a_bound():
    """On [0.5, 3] the lower end is no minimum and the upper one is not either; on [2.5, 3] the lower bound is."""
    found, _ = search_1d(_double_well, 2.5, 3.0, None, xtol=1e-12)
    assert [m for m, _ in found] == [2.5]
    found, _ = search_1d(_double_well, 0.5, 3.0, None, xtol=1e-12)
    np.testing.assert_allclose([m for m, _ in found], _double_well_minima()[1:], atol=1e-8)


@functools.lru_cache(maxsize=None)
def _model():
    return build_model(load_rotor(ROTOR), "branched")


def _shape_problem():
    model = _model()
    rotor = model.rotor
    stations = np.linspace(0.05, 0.95, 7) * rotor.shaft_length_m
    truth = ModalEvaluator(model, 4, ("Kc",)).modes([10.3])
    shape = truth.deflection_at(stations)
    labels = (1, 2, 3, 4)
    shapes = MeasuredShapes(rotor.name, labels, tuple(stations for _ in labels),
                            tuple(shape[:, i] * (1.0 + 0.01 * np.sin(np.arange(7) + i)) for i in range(4)))
    ev = ModalEvaluator(model, 4, ("Kc",))
    f = truth.frequencies_hz * 1.01
    freq = FrequencyBlock("frequencies", ev, f, 0.005 * f, (0, 1, 2, 3), labels)
    sigma = {lab: np.full(7, 0.02 * np.max(np.abs(shape[:, i]))) for i, lab in enumerate(labels)}
    shp = ShapeBlock("shapes", ev, shapes, {lab: i for i, lab in enumerate(labels)}, sigma)
    lo, hi = ev.bounds()
    return FitProblem((freq, shp), ev.specs, lo, hi), ev


def test_shape_block_jacobian_matches_finite_differences():
    problem, _ = _shape_problem()
    block = problem.blocks[1]
    u0, h = 10.4, 1e-5
    jac = block.jacobian(np.array([u0]))[:, 0]
    fd = (block.residual(np.array([u0 + h])) - block.residual(np.array([u0 - h]))) / (2 * h)
    assert block.size == jac.size == 28
    np.testing.assert_allclose(jac, fd, rtol=1e-4, atol=1e-6 * np.max(np.abs(fd)))


def test_stacked_blocks_cost_one_eigen_solve_per_point():
    problem, ev = _shape_problem()
    before = problem.evaluations
    for u in (10.1, 10.6):
        x = np.array([u])
        r, jac = problem.residual(x), problem.jacobian(x)
        assert r.shape == (4 + 28,) and jac.shape == (4 + 28, 1)
    assert problem.evaluations - before == 2
    outcome = minimise(problem, [np.array([10.5])])
    u = outcome.best.u
    r, jac = problem.residual(u), problem.jacobian(u)
    # a stationary point of the stacked chi-square, within the bounds
    assert abs(float(jac[:, 0] @ r)) <= 1e-6 * float(np.linalg.norm(jac) * np.linalg.norm(r))
    assert problem.lower[0] < u[0] < problem.upper[0]
    assert set(problem.chi2_by_block(u)) == {"frequencies", "shapes"}
    assert sum(problem.chi2_by_block(u).values()) == pytest.approx(outcome.best.chi2, rel=1e-12)
