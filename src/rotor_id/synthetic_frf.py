"""Synthetic impact-test FRFs from a modal model, and their Universal File (UFF 58 / 58b) bytes.

The truth is a modal superposition that shares no code with the
identification (:mod:`rotor_id.modal.ema`): for mass-normalised shapes
phi (n_nodes, n_modes), natural frequencies f_r (Hz) and damping ratios
zeta_r, the receptance between response j and reference k is

    H_jk(omega) = sum_r phi_jr phi_kr / (omega_r^2 - omega^2 + 2 i zeta_r omega_r omega)
                  - sum_rigid psi_j psi_k / omega^2,

and the accelerance is -omega^2 H_jk (at 0 Hz the rigid-body limit).
Noise (optional, :func:`add_frf_noise`) is complex Gaussian, per FRF, of
standard deviation ``noise`` times that FRF's RMS magnitude over the grid,
split equally between the real and imaginary parts.

:func:`free_free_beam_shapes` gives the exact Euler-Bernoulli free-free
beam modes (closed form) for a truth with no FE model at all;
:func:`rotor_impact_test` takes a rotor's modes from the exact reference
solver (:mod:`rotor_id.reference`), mass-normalised by their modal masses.

>>> import numpy as np
>>> x = np.linspace(0.0, 1.0, 5)
>>> phi, beta_l = free_free_beam_shapes(x, length_m=1.0, n_modes=2)
>>> np.round(beta_l, 4).tolist(), phi.shape
([4.73, 7.8532], (5, 2))
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

__all__ = [
    "free_free_beam_shapes",
    "modal_superposition_accelerance",
    "add_frf_noise",
    "rotor_impact_test",
    "frf_dataset",
    "grid_datasets",
    "uff_bytes",
    "UFF_ORDINATE_CODES",
]

#: Roots of cos(bL) cosh(bL) = 1, the free-free Euler-Bernoulli beam's elastic modes.
_BETA_L = (4.730040744862704, 7.853204624095838, 10.995607838001671, 14.137165491257464, 17.27875965739948)
#: FRF kind -> UFF 58 ordinate specific data type (8 displacement, 11 velocity, 12 acceleration).
UFF_ORDINATE_CODES = {"receptance": 8, "mobility": 11, "accelerance": 12}


def free_free_beam_shapes(x_m: np.ndarray, *, length_m: float, n_modes: int) -> tuple[np.ndarray, np.ndarray]:
    """Exact free-free beam mode shapes at ``x_m`` (n_x, n_modes), each max |.| = 1, and beta_r L.

    The r-th frequency is (beta_r L)^2 sqrt(EI / (rho A L^4)) / (2 pi).
    """
    if not 1 <= n_modes <= len(_BETA_L):
        raise ValueError(f"n_modes must be 1 to {len(_BETA_L)}")
    beta_l = np.array(_BETA_L[:n_modes])
    xi = np.asarray(x_m, dtype=float)[:, None] / length_m * beta_l[None, :]
    sigma = (np.cosh(beta_l) - np.cos(beta_l)) / (np.sinh(beta_l) - np.sin(beta_l))
    # cosh - sigma sinh loses digits for large arguments: write it with exp(-xi)
    cosh_minus = 0.5 * np.exp(xi) * (1.0 - sigma) + 0.5 * np.exp(-xi) * (1.0 + sigma)
    phi = cosh_minus + np.cos(xi) - sigma * np.sin(xi)
    return phi / np.max(np.abs(phi), axis=0), beta_l


def modal_superposition_accelerance(
    frequencies_hz: np.ndarray,
    *,
    natural_hz: Sequence[float],
    damping_ratios: Sequence[float],
    response_shapes: np.ndarray,
    reference_shapes: np.ndarray,
    rigid_response: np.ndarray | None = None,
    rigid_reference: np.ndarray | None = None,
    noise: float = 0.0,
    seed: int | None = None,
) -> np.ndarray:
    """Accelerance (n_f, n_resp, n_ref) of the modal model in the module docstring.

    ``response_shapes`` (n_resp, n_modes) and ``reference_shapes`` (n_ref,
    n_modes) are the elastic shapes at the response and reference nodes
    (1/sqrt(kg)); ``rigid_*`` (n, n_rigid) the rigid-body shapes.
    """
    f = np.asarray(frequencies_hz, dtype=float)
    w = 2.0 * np.pi * f[:, None]
    wr = 2.0 * np.pi * np.asarray(natural_hz, dtype=float)[None, :]
    zeta = np.asarray(damping_ratios, dtype=float)[None, :]
    modal = 1.0 / (wr**2 - w**2 + 2j * zeta * wr * w)  # (n_f, n_modes)
    receptance_acc = -(w**2) * modal  # accelerance per unit residue
    H = np.einsum("fr,jr,kr->fjk", receptance_acc, np.asarray(response_shapes), np.asarray(reference_shapes))
    if rigid_response is not None:
        H = H + np.einsum("jr,kr->jk", np.asarray(rigid_response), np.asarray(rigid_reference))[None, :, :]
    return add_frf_noise(H, noise, seed) if noise else H


def add_frf_noise(H: np.ndarray, noise: float, seed: int | None) -> np.ndarray:
    """``H`` (n_f, n_resp, n_ref) plus complex Gaussian noise of standard deviation ``noise`` x each FRF's RMS
    magnitude over the grid, split equally between the real and imaginary parts (white, independent lines).

    The noise of :func:`modal_superposition_accelerance` and :func:`rotor_impact_test` (the same draws for
    the same ``seed``), for many noise draws of one noise-free truth.
    """
    rng = np.random.default_rng(seed)
    rms = np.sqrt(np.mean(np.abs(H) ** 2, axis=0, keepdims=True))
    e = rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape)
    return H + noise * rms * e / np.sqrt(2.0)


def _truth_values(model_name: str, values) -> dict[str, float] | None:
    """``values`` as a name -> value mapping: None, a mapping, or the model's parameter vector (one entry)."""
    from .core_models import core_model
    from .errors import ModelError

    if values is None or isinstance(values, Mapping):
        return None if values is None else dict(values)
    vec = np.atleast_1d(np.asarray(values, dtype=float))
    name = core_model(model_name).parameter
    if name is None or vec.size != 1:
        raise ModelError(f"the {model_name!r} truth takes {'no parameter' if name is None else 'one parameter, ' + name}; "
                         f"got values {list(vec)!r} (pass a mapping such as {{'Kc': 2e10}} to name them)")
    return {name: float(vec[0])}


def rotor_impact_test(
    rotor,
    model_name: str,
    values=None,
    *,
    positions_m,
    f_max_hz: float,
    df_hz: float = 2.0,
    reference_index: int = 0,
    damping_ratio: float = 0.01,
    noise: float = 0.005,
    seed: int | None = None,
    truth=None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Synthetic impact test of a rotor: ``(frequencies_hz, H, true_hz)``.

    The truth is the exact, mesh-free reference solver (:mod:`rotor_id.reference`,
    no FE code): ``truth`` (a :class:`~rotor_id.reference.ReferenceRotor`, e.g.
    with a hidden mechanism) if given, else the core model ``model_name`` at
    ``values`` (None: the paper's default; a mapping by name, e.g. ``{"Kc": 2e10}``
    or with ``"Kr"``; or the model's one-entry parameter vector) through
    :func:`rotor_id.synthetic.reference_truth`. Its elastic modes below
    ``f_max_hz`` (``true_hz``), mass-normalised by their modal masses
    (:func:`rotor_id.reference.modal_masses`) and read on the surface at
    ``positions_m`` (the core's deflection within the core span, formats.md
    section 3), each with ``damping_ratio``, give the accelerance H
    (n_f, n_positions, 1) for the hammer at ``positions_m[reference_index]``, on
    0, df, ... < f_max Hz, with ``noise`` as in
    :func:`modal_superposition_accelerance`. The rigid-body modes are left out
    (their constant mass line is absorbed by the identification's lower residual).
    """
    from .reference import mass_normalised_deflection_at, solve_reference
    from .synthetic import reference_truth

    ref = truth if truth is not None else reference_truth(rotor, model_name, _truth_values(model_name, values))
    n = 4
    while True:
        modes = solve_reference(ref, n)
        if modes.frequencies_hz[-1] > f_max_hz or n >= 24:
            break
        n *= 2
    keep = modes.frequencies_hz < f_max_hz
    phi = mass_normalised_deflection_at(modes, np.asarray(positions_m, dtype=float), "surface")[:, keep]
    freq = np.arange(0.0, f_max_hz, df_hz)
    H = modal_superposition_accelerance(freq, natural_hz=modes.frequencies_hz[keep],
                                        damping_ratios=np.full(int(keep.sum()), damping_ratio), response_shapes=phi,
                                        reference_shapes=phi[reference_index:reference_index + 1], noise=noise, seed=seed)
    return freq, H, np.asarray(modes.frequencies_hz[keep], dtype=float)


def _node_dataset(positions_m: Mapping[int, float]) -> dict:
    import pyuff

    nodes = sorted(positions_m)
    return pyuff.prepare_15(
        node_nums=nodes,
        def_cs=[0] * len(nodes),
        disp_cs=[0] * len(nodes),
        color=[1] * len(nodes),
        x=[float(positions_m[n]) for n in nodes],
        y=[0.0] * len(nodes),
        z=[0.0] * len(nodes),
    )


def frf_dataset(frequencies_hz, data, *, response: tuple[int, int], reference: tuple[int, int],
                kind: str = "accelerance", binary: bool = False, func_type: int = 4) -> dict:
    """One pyuff dataset-58 dict: ``response``/``reference`` are (node, direction code)."""
    import pyuff

    x = np.asarray(frequencies_hz, dtype=float)
    even = bool(np.allclose(np.diff(x), x[1] - x[0], rtol=1e-12, atol=0.0))
    return pyuff.prepare_58(
        binary=int(binary),
        func_type=func_type,
        rsp_node=int(response[0]),
        rsp_dir=int(response[1]),
        ref_node=int(reference[0]),
        ref_dir=int(reference[1]),
        rsp_ent_name="rotor",
        ref_ent_name="rotor",
        id1=f"FRF {response[0]}/{reference[0]}",
        data=np.asarray(data, dtype=complex),
        x=x,
        abscissa_spacing=int(even),  # 1: minimum and step only; 0: every abscissa written
        abscissa_spec_data_type=18,
        ordinate_spec_data_type=UFF_ORDINATE_CODES[kind],
        orddenom_spec_data_type=13,
    )


def uff_bytes(datasets: Sequence[dict]) -> bytes:
    """The bytes of a Universal File holding pyuff ``datasets`` (written by pyuff in a private temp folder)."""
    import pyuff

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "frf.uff"
        path.touch()
        # mode "add" into an empty file: pyuff 2.5's "overwrite" truncates the header of a binary 58 written first
        pyuff.UFF(os.fspath(path)).write_sets(list(datasets), mode="add")
        return path.read_bytes()


def grid_datasets(frequencies_hz, H, *, response_nodes, reference_nodes, direction: int = 2,
                  binary: bool = False, positions_m: Mapping[int, float] | None = None) -> list[dict]:
    """Dataset 15 (when ``positions_m``) and one dataset 58 per pair of the accelerance ``H`` (n_f, n_resp, n_ref)."""
    sets = [] if positions_m is None else [_node_dataset(positions_m)]
    for j, r in enumerate(response_nodes):
        for k, q in enumerate(reference_nodes):
            sets.append(frf_dataset(frequencies_hz, H[:, j, k], response=(r, direction), reference=(q, direction), binary=binary))
    return sets
