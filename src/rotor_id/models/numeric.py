"""Numeric evaluation of a CasADi function into NumPy arrays, without the DM round trip.

Calling a ``casadi.Function`` on numbers returns ``DM`` objects whose conversion to
NumPy (``np.array(dm)``) goes element by element through Python: about 35 us per
output for the stiffness and mass nonzeros of a 100-DOF model, twice the cost of the
evaluation itself. :func:`evaluate` instead evaluates through the function's
``buffer()`` (CasADi >= 3.6) straight into NumPy arrays: about 5 us for both outputs.
The buffers live per thread (a buffer is not re-entrant) and are not part of any
pickled object: a dict per thread keyed by ``id(fn)`` whose entry holds ``fn`` itself (so the
id cannot be reused for another function while the entry lives, and a hit is checked with
``is``), at most :data:`_MAX_CACHED` entries, all dropped when full (a fit or a diagnosis uses a
few models' functions at a time). ``id`` rather than the function as the key: a look-up by
CasADi's ``Function.__hash__`` took 5.1 us against 0.49 us by ``id`` (timeit, load about 10).
"""

from __future__ import annotations

import threading

import casadi as ca
import numpy as np

__all__ = ["evaluate"]

_LOCAL = threading.local()
_MAX_CACHED = 64


def _buffers(fn: ca.Function):
    cache = getattr(_LOCAL, "cache", None)
    if cache is None:
        cache = _LOCAL.cache = {}
    entry = cache.get(id(fn))
    if entry is None or entry[0] is not fn:
        if len(cache) >= _MAX_CACHED:
            cache.clear()
        buf, run = fn.buffer()
        arg = np.zeros(fn.nnz_in(0))
        res = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())]
        buf.set_arg(0, memoryview(arg))
        for i, r in enumerate(res):
            buf.set_res(i, memoryview(r))
        shapes = [(fn.size2_out(i), fn.size1_out(i)) for i in range(fn.n_out())]
        entry = cache[id(fn)] = (fn, buf, run, arg, res, shapes)
    return entry


def evaluate(fn: ca.Function, x: np.ndarray) -> tuple[np.ndarray, ...]:
    """Every output of the one-input ``fn`` at ``x``, each as a new array shaped (size1, size2) like ``np.array(DM)``.

    Outputs must be dense (as ``ca.densify`` makes them); ``x`` a dense vector of ``fn``'s input size.

    >>> s = ca.SX.sym("s", 2)
    >>> f = ca.Function("f", [s], [ca.vertcat(s[0] * s[1], s[0] + 1), ca.densify(ca.jacobian(s[0] * s[1], s))])
    >>> [a.tolist() for a in evaluate(f, np.array([2.0, 3.0]))]
    [[[6.0], [3.0]], [[3.0, 2.0]]]
    """
    _, _, run, arg, res, shapes = _buffers(fn)
    arg[:] = np.asarray(x, dtype=float).ravel()
    run()
    return tuple(r.reshape(shape).T.copy() for r, shape in zip(res, shapes))
