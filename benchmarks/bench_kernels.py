"""Before/after times of the two numerical kernels of every fit, per model size, in one run.

1. The free-free eigen-solve of :func:`rotor_id.modal.solve_modes`. Before: the dense
   LAPACK solve up to 400 DOFs, ARPACK shift-invert Lanczos above (reproduced here by
   setting ``DENSE_MAX_DOF = 400`` and refusing the banded solve, which makes
   ``solve_eigenproblem_sparse`` fall back to ARPACK). After: the dense solve up to
   ``DENSE_MAX_DOF``, the banded shift-invert block Krylov solve above.
2. Nelson's mode-shape derivatives :func:`rotor_id.modal.mode_shape_sensitivities`.
   Before: a copy of the previous code (one sparse LU of the reduced ``K - lambda M``
   per mode, built by deleting a row and column, and one solve and residual check per
   parameter), kept here as the reference. After: the banded version.

Also the three eigen-solvers alone on the same pencil (dense, banded Krylov, ARPACK),
whichever the switch picks, to place ``DENSE_MAX_DOF``.

Models: the branched model with ``core_shear`` and ``interface_rotation`` (3 parameters)
of bundled rotors, at the diagnosis mesh (element length min(L/80, core/16)) scaled by a
factor, so 108 to ~430 DOFs. Printed: the median time per call over ``--repeats`` rounds
of ``--calls`` calls, the ratio before/after, the agreement of the results, and the load
average (os.getloadavg) before and after: figures under load are not final.

With ``--diagnose ROTOR ...``, also whole diagnoses (clean data and a hidden core_shear,
the cases of tests/test_discrepancy.py) with both kernels as before and as now.

    PYTHONPATH=src OMP_NUM_THREADS=1 python benchmarks/bench_kernels.py [--calls 20] [--repeats 5] [--diagnose 225IIP 560IIP]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg

from rotor_id.io import load_rotor
from rotor_id.modal import eigen, mode_shape_sensitivities, shape_sensitivity, solve_modes
from rotor_id.modal.sensitivity import eigenvalue_sensitivities
from rotor_id.modal.shift_invert import lowest_eigenpairs
from rotor_id.models import ModelOptions, build_model
from rotor_id.paper.tables import rotors_dir

CASES = (("225IIP", 2.0), ("225IIP", 1.4), ("225IIP", 1.0), ("560IIP", 1.0), ("250IVP", 1.0), ("225IIP", 0.5), ("560IIP", 0.5))
EXTENSIONS = ("core_shear", "interface_rotation")
N_MODES = (6, 8)  # elastic modes: 10 and 12 eigenpairs solved with the rigid ones and the margin
N_SHAPE_MODES = 6
PREVIOUS_DENSE_MAX_DOF = 400


def _nelson_before(modes) -> np.ndarray:
    """The previous mode_shape_sensitivities (sparse LU per mode, a solve per parameter), all modes."""
    model = modes.model
    k, m = (sp.csc_matrix(a) for a in model.sparse_matrices(modes.parameter_values))
    dk, dm = model.sparse_matrix_derivatives(modes.parameter_values)
    dlam = eigenvalue_sensitivities(modes)
    out = np.empty((model.n_dof, modes.n_modes, model.n_parameters))
    n = model.n_dof
    for i in range(modes.n_modes):
        lam, phi = float(modes.eigenvalues[i]), modes.shapes[:, i]
        a = (k - lam * m).tocsc()
        keep = np.delete(np.arange(n), 2 * int(np.argmax(np.abs(phi[0::2]))))
        lu = scipy.sparse.linalg.splu(a[keep][:, keep].tocsc())
        mphi = m @ phi
        for j, (dkj, dmj) in enumerate(zip(dk, dm)):
            rhs = -(dkj @ phi - lam * (dmj @ phi) - dlam[i, j] * mphi)
            v = np.zeros(n)
            v[keep] = lu.solve(rhs[keep])
            scale = max(np.linalg.norm(rhs), np.linalg.norm(a @ v), 1e-300)
            assert np.linalg.norm(a @ v - rhs) <= 1e-6 * scale
            out[:, i, j] = v + (-float(mphi @ v) - 0.5 * float(phi @ (dmj @ phi))) * phi
    return out


def _previous_solve_modes(model, n_modes: int):
    saved = eigen.DENSE_MAX_DOF, eigen.lowest_eigenpairs
    eigen.DENSE_MAX_DOF, eigen.lowest_eigenpairs = PREVIOUS_DENSE_MAX_DOF, lambda *a, **kw: None
    try:
        return solve_modes(model, None, n_modes)
    finally:
        eigen.DENSE_MAX_DOF, eigen.lowest_eigenpairs = saved


def _median_ms(fn, calls: int, repeats: int) -> float:
    fn()
    rounds = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        rounds.append((time.perf_counter() - t0) / calls)
    return 1e3 * float(np.median(rounds))


def _model(name: str, factor: float):
    rotor = load_rotor(rotors_dir() / f"{name}.toml")
    h = factor * min(rotor.shaft_length_m / 80, rotor.core.length_m / 16)
    return build_model(rotor, "branched", ModelOptions(element_length_m=h), extensions=EXTENSIONS)


def _shape_error(a: np.ndarray, b: np.ndarray, m) -> float:
    a = a * np.sign(np.einsum("ij,ij->j", a, m @ b))
    return float(np.max(np.linalg.norm(a - b, axis=0) / np.linalg.norm(b, axis=0)))


def _eigen_row(model, n_modes: int, calls: int, repeats: int) -> str:
    before, after = _previous_solve_modes(model, n_modes), solve_modes(model, None, n_modes)
    _, m = model.sparse_matrices()
    t_before = _median_ms(lambda: _previous_solve_modes(model, n_modes), calls, repeats)
    t_after = _median_ms(lambda: solve_modes(model, None, n_modes), calls, repeats)
    old = "dense" if model.n_dof <= PREVIOUS_DENSE_MAX_DOF else "ARPACK"
    new = "dense" if model.n_dof <= eigen.DENSE_MAX_DOF else "banded"
    lam = np.max(np.abs(after.eigenvalues / before.eigenvalues - 1))
    return (f"  solve_modes({n_modes} modes): {old:6s} {t_before:7.2f} ms -> {new:6s} {t_after:6.2f} ms  "
            f"x{t_before / t_after:4.2f}   |dlambda/lambda| {lam:.1e}, shape {_shape_error(after.shapes, before.shapes, m):.1e}")


def _solver_row(model, n_modes: int, calls: int, repeats: int) -> str:
    """The three eigen-solvers on the same pencil, whichever the switch picks (for placing it)."""
    n_want = n_modes + 4
    kd, md = model.matrices()
    k, m = model.sparse_matrices()
    shift = -eigen.SHIFT_FRACTION * eigen._first_eigenvalue_estimate(k, m, model.node_x_m, model.n_dof)
    dense = _median_ms(lambda: eigen.solve_eigenproblem(kd, md, n_want), calls, repeats)
    banded = _median_ms(lambda: lowest_eigenpairs(k, m, n_want, shift), calls, repeats)
    arpack = _median_ms(lambda: scipy.sparse.linalg.eigsh(k, k=n_want, M=m, sigma=shift, which="LM"), calls, repeats)
    return f"  {n_want} pairs alone: dense {dense:6.2f} ms, banded Krylov {banded:6.2f} ms, ARPACK {arpack:6.2f} ms"


def _nelson_row(model, calls: int, repeats: int) -> str:
    modes = solve_modes(model, None, N_SHAPE_MODES)
    before, after = _nelson_before(modes), mode_shape_sensitivities(modes)
    rel = np.max(np.linalg.norm(after - before, axis=0) / np.linalg.norm(before, axis=0))
    t_before = _median_ms(lambda: _nelson_before(modes), calls, repeats)
    t_after = _median_ms(lambda: mode_shape_sensitivities(modes), calls, repeats)
    return (f"  mode_shape_sensitivities({N_SHAPE_MODES} modes x {model.n_parameters} parameters): "
            f"{t_before:6.2f} ms -> {t_after:5.2f} ms  x{t_before / t_after:4.2f}   relative difference {rel:.1e}")


def _previous_shape_sensitivities(modes, *, only=None) -> np.ndarray:
    """:func:`_nelson_before` behind the public signature (NaN for the modes not wanted)."""
    model = modes.model
    out = np.full((model.n_dof, modes.n_modes, model.n_parameters), np.nan)
    wanted = list(range(modes.n_modes)) if only is None else sorted({int(i) for i in only})
    out[:, wanted, :] = 0.0
    if model.n_parameters:
        shape_sensitivity._check_distinct(modes.eigenvalues, wanted)
        out[:, wanted, :] = _nelson_before(modes)[:, wanted, :]
    return out


@contextlib.contextmanager
def _previous_kernels():
    """Both kernels as before, for a whole diagnosis (the fit's shape residual calls Nelson by name)."""
    from rotor_id.modal.shapes import residual as shape_residual

    saved = eigen.DENSE_MAX_DOF, eigen.lowest_eigenpairs, shape_residual.mode_shape_sensitivities
    eigen.DENSE_MAX_DOF, eigen.lowest_eigenpairs = PREVIOUS_DENSE_MAX_DOF, lambda *a, **kw: None
    shape_residual.mode_shape_sensitivities = _previous_shape_sensitivities
    try:
        yield
    finally:
        eigen.DENSE_MAX_DOF, eigen.lowest_eigenpairs, shape_residual.mode_shape_sensitivities = saved


def _diagnosis_rows(rotors: list[str]) -> None:
    """One diagnose(heldout=True) per case (clean data, hidden core_shear) of tests/test_discrepancy.py, before/after."""
    import importlib.util
    import warnings
    from pathlib import Path

    from rotor_id.discrepancy.diagnose import diagnose

    spec = importlib.util.spec_from_file_location("_cases", Path(__file__).resolve().parents[1] / "tests" / "test_discrepancy.py")
    cases = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cases)
    warnings.simplefilter("ignore")
    for name in rotors:
        for label, data in (("clean", cases.measured(name, None, 1000)), ("core_shear", cases.measured(name, "core_shear", 1))):
            times, verdicts = {}, {}
            for when in ("before", "after", "before", "after"):
                with _previous_kernels() if when == "before" else contextlib.nullcontext():
                    t0 = time.perf_counter()
                    d = diagnose(cases.rotor(name), data, heldout=True)
                    times.setdefault(when, []).append(time.perf_counter() - t0)
                    verdicts.setdefault(when, set()).add((d.verdict, d.causes))
            fmt = lambda ts: "/".join(f"{t:.2f}" for t in ts)  # noqa: E731
            print(f"  diagnose {name} {label}: before {fmt(times['before'])} s -> after {fmt(times['after'])} s "
                  f"(x{min(times['before']) / min(times['after']):.2f} best of 2); same verdict and causes: "
                  f"{verdicts['before'] == verdicts['after']} {sorted(verdicts['after'])}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--calls", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--diagnose", nargs="*", default=[], metavar="ROTOR",
                        help="also time whole diagnoses of these bundled rotors before/after (e.g. 225IIP 560IIP)")
    args = parser.parse_args()
    print(f"load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())} "
          f"(OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}, {os.cpu_count()} CPUs); "
          f"DENSE_MAX_DOF {PREVIOUS_DENSE_MAX_DOF} -> {eigen.DENSE_MAX_DOF}")
    for name, factor in CASES:
        model = _model(name, factor)
        print(f"{name}, element length x{factor}: {model.n_dof} DOFs")
        for n_modes in N_MODES:
            print(_eigen_row(model, n_modes, args.calls, args.repeats))
            print(_solver_row(model, n_modes, args.calls, args.repeats))
        print(_nelson_row(model, args.calls, args.repeats))
    if args.diagnose:
        print("whole diagnoses (the cases of tests/test_discrepancy.py, heldout=True), two runs each:")
        _diagnosis_rows(args.diagnose)
    print(f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
