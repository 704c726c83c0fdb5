"""The dense (LAPACK) and sparse (banded shift-invert block Krylov, ARPACK as its fallback)
eigen-solvers agree across their switch.

``solve_modes`` uses the dense solve up to ``DENSE_MAX_DOF`` DOFs and the
sparse one above. Two branched models of a bundled rotor, one at the
threshold and one just above it, are each solved both ways (forcing the
path by moving the threshold), at a default, a low and a stiff ``Kc``.
The reference of each is the other solver; ``pytest -s`` prints the figures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rotor_id.io import load_rotor
from rotor_id.modal import eigen, mac_matrix, solve_modes
from rotor_id.models import build_model

ROTOR = load_rotor(Path(__file__).resolve().parents[1] / "measurements" / "rotors" / "250IVP.toml")
# element lengths giving 180 DOFs (= DENSE_MAX_DOF: dense) and 184 (the next mesh up: sparse)
AT_THRESHOLD_H_M = 0.0144
ABOVE_H_M = 0.0141
N_MODES = 6
# Measured (pytest -s; sparse = the banded Krylov solve): relative frequency differences 8e-15
# to 3.4e-10, the largest on the lowest modes at Kc = 1e7 N/m (the core rattling on a soft
# layer: the dense solve's Cholesky of M loses digits there); 1 - MAC below 1.1e-15 (with
# ARPACK, before: 4.4e-9 and 3e-15). Tolerances: margins of about 300 and 1e5 (MAC is
# quadratic in the shape error, so round-off sets its floor).
FREQUENCY_RTOL = 1e-7
ONE_MINUS_MAC_MAX = 1e-10


def _solve(model, values, dense: bool, monkeypatch):
    calls = []
    real = eigen.solve_eigenproblem if dense else eigen.solve_eigenproblem_sparse
    name = "solve_eigenproblem" if dense else "solve_eigenproblem_sparse"
    with monkeypatch.context() as patch:
        patch.setattr(eigen, "DENSE_MAX_DOF", 10**9 if dense else 0)
        patch.setattr(eigen, name, lambda *a, **k: calls.append(1) or real(*a, **k))
        modes = solve_modes(model, values, N_MODES)
    assert calls, f"{name} was not used"
    return modes


def _default_path(model, values, monkeypatch) -> str:
    used = []
    with monkeypatch.context() as patch:
        for name in ("solve_eigenproblem", "solve_eigenproblem_sparse"):
            real = getattr(eigen, name)
            patch.setattr(eigen, name, lambda *a, _r=real, _n=name, **k: used.append(_n) or _r(*a, **k))
        solve_modes(model, values, N_MODES)
    return used[0]


@pytest.fixture(scope="module")
def models():
    below = build_model(ROTOR, "branched", element_length_m=AT_THRESHOLD_H_M)
    above = build_model(ROTOR, "branched", element_length_m=ABOVE_H_M)
    assert below.n_dof == eigen.DENSE_MAX_DOF < above.n_dof <= eigen.DENSE_MAX_DOF + 4, (
        f"the meshes ({below.n_dof}, {above.n_dof} DOFs) no longer straddle DENSE_MAX_DOF = {eigen.DENSE_MAX_DOF}: adjust them"
    )
    return below, above


@pytest.mark.parametrize("kc", [5.1e10, 1e7, 1e14])
def test_dense_and_sparse_agree_on_both_sides_of_the_switch(models, kc, monkeypatch):
    below, above = models
    assert _default_path(below, [kc], monkeypatch) == "solve_eigenproblem"
    assert _default_path(above, [kc], monkeypatch) == "solve_eigenproblem_sparse"
    solved = {}
    for model in (below, above):
        dense, sparse = _solve(model, [kc], True, monkeypatch), _solve(model, [kc], False, monkeypatch)
        rel = np.abs(sparse.frequencies_hz / dense.frequencies_hz - 1.0)
        one_minus_mac = 1.0 - np.diag(mac_matrix(dense.shapes, sparse.shapes))
        print(f"\nKc = {kc:g}, {model.n_dof} DOFs: |f_sparse / f_dense - 1| = {np.array2string(rel, precision=1)}; "
              f"1 - MAC = {np.array2string(one_minus_mac, precision=1)}")
        assert np.all(rel < FREQUENCY_RTOL) and np.all(one_minus_mac < ONE_MINUS_MAC_MAX)
        # same sign convention both ways (largest shaft deflection positive)
        assert np.all(np.einsum("ij,ij->j", dense.shapes, sparse.shapes) > 0)
        solved[model.n_dof] = dense.frequencies_hz, sparse.frequencies_hz
    # across the switch (default paths: dense below, sparse above) the frequencies move by the mesh change alone
    (d_below, _), (d_above, s_above) = solved[below.n_dof], solved[above.n_dof]
    jump, mesh = np.abs(s_above / d_below - 1.0), np.abs(d_above / d_below - 1.0)
    print(f"across the switch: |f(sparse, {above.n_dof}) / f(dense, {below.n_dof}) - 1| = {np.array2string(jump, precision=2)}"
          f" (the mesh alone, both dense: {np.array2string(mesh, precision=2)})")
    np.testing.assert_allclose(jump, mesh, rtol=0, atol=FREQUENCY_RTOL)
