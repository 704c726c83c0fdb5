"""The one-variable search's pruning of intervals where the chi-square's slope keeps one sign.

References are independent of the search: closed-form residuals and a dense grid.
"""

import numpy as np

from rotor_id.fit.search import _one_signed_slope, search_1d


def _atan_pair(u):
    """Two monotone residuals whose roots (0.2, 0.8) pull apart: chi-square minima near both."""
    c = np.array([0.2, 0.8])
    z = 50.0 * (u - c)
    return np.arctan(z), 50.0 / (1.0 + z * z)


def test_one_signed_slope_needs_every_residual_monotone_signed_and_pulling_one_way():
    below = (np.array([-2.0, -1.0]), np.array([1.0, 3.0]))  # both below their roots, rising
    nearer = (np.array([-1.0, -0.5]), np.array([2.0, 1.0]))
    assert _one_signed_slope(below, nearer)
    crossed = (np.array([0.5, -0.5]), np.array([2.0, 1.0]))  # the first residual changed sign: its root inside
    assert not _one_signed_slope(below, crossed)
    turned = (np.array([-1.0, -0.5]), np.array([-2.0, 1.0]))  # a slope changed sign: not monotone
    assert not _one_signed_slope(below, turned)
    apart = (np.array([-2.0, 1.0]), np.array([1.0, 3.0]))  # one pulls up, one down: a minimum may hide
    assert not _one_signed_slope(apart, (np.array([-1.0, 2.0]), np.array([1.0, 3.0])))


def test_search_still_finds_both_minima_between_the_roots():
    minima, points = search_1d(_atan_pair, 0.0, 1.0, None)
    grid = np.linspace(0.0, 1.0, 200001)
    chi = sum(np.arctan(50.0 * (grid - c)) ** 2 for c in (0.2, 0.8))
    interior = np.flatnonzero((chi[1:-1] < chi[:-2]) & (chi[1:-1] < chi[2:])) + 1
    assert len(interior) == 2  # the reference: two local minima, symmetric about 0.5
    found = sorted(u for u, ok in minima if ok)
    assert len(found) == 2
    np.testing.assert_allclose(found, grid[interior], atol=2e-5)  # the grid's spacing is 5e-6


def _tanh_pair(u):
    """Residuals tanh(5 (u - 0.7)) and tanh(6 (u - 0.75)): monotone, roots 0.7 and 0.75."""
    z = np.array([5.0 * (u - 0.7), 6.0 * (u - 0.75)])
    return np.tanh(z), np.array([5.0, 6.0]) / np.cosh(z) ** 2


def test_intervals_outside_every_root_cost_no_probe(monkeypatch):
    minima, points = search_1d(_tanh_pair, 0.0, 1.0, None)
    # the reference minimum: root of the chi-square's slope by bisection on the closed form
    slope = lambda u: float(_tanh_pair(u)[0] @ _tanh_pair(u)[1])  # noqa: E731
    a, b = 0.7, 0.75
    for _ in range(60):
        a, b = (a, (a + b) / 2) if slope((a + b) / 2) > 0 else ((a + b) / 2, b)
    # the search stops at a promised chi-square decrease below FTOL (1 + chi2) = 1e-10: with the
    # curvature 2 (5^2 + 6^2) there, that leaves u to sqrt(2e-10 / 122) = 1.3e-6
    assert len(minima) == 1 and abs(minima[0][0] - a) < 2e-6
    # left of 0.7 every residual is negative and rising: no point is spent between 0 and the first
    # evaluated point left of the roots (without the rule the search probes next to 0, measured: 0.056)
    left = sorted(u for u in points if u < 0.7)
    assert left[0] == 0.0 and len(left) == 2 and left[1] > 0.3
    import rotor_id.fit.search as search

    monkeypatch.setattr(search, "_one_signed_slope", lambda pa, pb: False)
    _, without = search_1d(_tanh_pair, 0.0, 1.0, None)
    assert len(without) == len(points) + 1  # the rule saves that probe
