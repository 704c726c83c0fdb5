"""Screening: every candidate's gain predicted from the sensitivities at the base fit.

At the base optimum each mechanism form's effect on the stacked weighted residual ``r`` (the
frequencies and, with shapes, the shape rows) is linearised: the base parameter by its exact
Jacobian column, each free parameter of the form by the **secant** from its neutral value to a
plausible probe magnitude (the form's other free parameters at its start values, where it gives
them) (a secant, not the derivative at the neutral value: at an end mass of
0 kg, or Kr at its lower bound on a log scale, the derivative says little about a present
mechanism). The predicted chi-square drop is that of the bounded linear least-squares problem
``min |r + A d|^2`` (:func:`scipy.optimize.lsq_linear`, each parameter within its range: one whose neutral value is on a
bound moves only into its range), and its solution is the refit's start.

The columns come from one model holding every candidate mechanism at once (the *library
model*: at the neutral values of the others it is the one-mechanism model), so screening costs
one residual evaluation (one eigen-solve) per free parameter of the library.

**Recall.** A prediction can be low for a present mechanism (a large end inertia whose effect
is far from linear; Kr of 1e9 N m/rad against a secant to 1e7). The diagnosis therefore never
drops a mechanism on the prediction alone (:mod:`rotor_id.discrepancy.selection`): the best
:data:`N_REFIT` families are refitted whatever their prediction, and every family predicted to
gain at least :data:`RECALL_FRACTION` of the best prediction; when none of those explains the
data, **every** remaining family is refitted before anything larger (a set-aside shaped mode, a
pair) is tried or ``unexplained`` said; and before alternatives are read, any family predicted to
gain a fifth of the chosen one's achieved gain is refitted (``selection.RIVAL_FRACTION``). So a single mechanism above the detection
limit is never left unrefitted when no other single explains the data.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import scipy.optimize

from ..errors import RotorIdError
from ..fit.evaluation import ModalEvaluator
from ..modal.shapes import MacTracker, Pairing, mac_pairing, order_places
from ..fit.single import EXTRA_PAIRING_MODES, fit_problem
from ..modal.solve_cache import SolveCache
from ..models.base import FEModel
from ..models.extensions import EXTENSIONS
from .candidates import Term

__all__ = ["N_REFIT", "RECALL_FRACTION", "Screened", "PredictionMemo", "Screen", "LinearScreen", "HeldOutScreen"]

#: Families refitted whatever their predicted gain (the best this many by prediction).
N_REFIT = 5
#: A family predicted to gain at least this fraction of the best family's predicted gain is refitted.
RECALL_FRACTION = 0.25


@dataclass(frozen=True)
class Screened:
    """A linearised prediction: the terms, the predicted chi-square drop, the start (name -> SI value)."""

    terms: tuple[Term, ...]
    predicted_drop: float
    start: dict[str, float]


class PredictionMemo:
    """The predictions one linearisation made (:meth:`Screen.predict`), by the exact values they
    depend on: per term its mechanism and form, and the held values and probe (SI, as floats) of
    each of its secant columns. A screening asks for the same prediction again (the families'
    ranking, each refitted family's forms, the pair search's ranking: on the paper's 315IIP 846
    predictions, 623 distinct). ``hits`` and ``misses`` count the look-ups."""

    def __init__(self) -> None:
        self.hits = 0
        self.misses = 0
        self._made: dict[tuple, Screened] = {}

    def __len__(self) -> int:
        return len(self._made)

    def get(self, key: tuple) -> Screened | None:
        got = self._made.get(key)
        if got is not None:
            self.hits += 1
        return got

    def put(self, key: tuple, value: Screened) -> Screened:
        self.misses += 1
        self._made[key] = value
        return value


class Screen:
    """A linearisation of the stacked weighted residual at one point: ``r0`` (shape (n_rows,)),
    ``base_column`` (the base parameter's, (n_rows,)), ``u0`` (every library parameter's fit
    variable there), the parameters' specs and the rotor; subclasses give the secant columns
    (:meth:`column`). :meth:`predict` is the screening's prediction (module docstring), its drop
    counted from ``reference_drop``, what the base parameter alone gains in the linearisation
    (0 at the data's own base fit).
    """

    rotor: object
    r0: np.ndarray
    base_column: np.ndarray
    u0: np.ndarray
    reference_drop: float = 0.0
    memo: PredictionMemo  # the predictions made at this linearisation
    _specs: dict
    _names: tuple[str, ...]

    def column(self, name: str, held: Mapping[str, float], probe: float) -> np.ndarray | None:
        raise NotImplementedError

    def _u_with(self, values: Mapping[str, float]) -> np.ndarray:
        u = self.u0.copy()
        for name, value in values.items():
            u[self._names.index(name)] = self._specs[name].to_internal(float(value))
        return u

    @staticmethod
    def _column_key(name: str, held: Mapping[str, float], probe: float) -> tuple:
        return name, tuple(sorted(held.items())), float(probe)

    def _probe(self, term: Term, name: str) -> float:
        form = term.form_of(self.rotor)
        if name in form.start:
            return float(form.start[name])
        ext = EXTENSIONS[term.extension]
        names = [p.name for p in ext.parameters(self.rotor)]
        value = float(ext.probe_values(self.rotor)[names.index(name)])
        if value == self._specs[name].default:  # a probe at the neutral value says nothing: go halfway to the far bound
            spec = self._specs[name]
            far = spec.upper if abs(spec.upper - spec.default) >= abs(spec.default - spec.lower) else spec.lower
            value = spec.from_internal(0.5 * (spec.to_internal(spec.default) + spec.to_internal(far)))
        return value

    # ------------------------------------------------------------- prediction
    def _secants(self, terms: Sequence[Term]) -> tuple[dict[str, float], list[tuple[str, dict[str, float], float]]]:
        """The values ``terms`` hold (name -> SI) and each secant column's (name, held values, probe)."""
        held_all: dict[str, float] = {}
        secants = []
        for term in terms:
            form = term.form_of(self.rotor)
            held = {k: float(v) for k, v in form.fixed.items()}
            held_all.update(held)
            for name in form.free:
                # the other free parameters at the form's start values, where it gives them: a lost
                # zone's length is probed where the form starts its centre (an end), not mid-stack
                others = {k: float(v) for k, v in form.start.items() if k != name and k in form.free}
                secants.append((name, {**held, **others}, self._probe(term, name)))
        return held_all, secants

    def predict(self, terms: Sequence[Term], memo: PredictionMemo | None = None) -> Screened:
        """The predicted chi-square drop of refitting the base parameter with ``terms``' free parameters;
        ``memo``: the predictions this linearisation already made (default its own, :attr:`memo`)."""
        memo = self.memo if memo is None else memo
        held_all, secants = self._secants(terms)
        key = (tuple((t.extension, t.form) for t in terms), tuple(sorted(held_all.items())),
               tuple(self._column_key(*s) for s in secants))
        got = memo.get(key)
        return got if got is not None else memo.put(key, self._predict(tuple(terms), held_all, secants))

    def _predict(self, terms: tuple[Term, ...], held_all: dict[str, float],
                 secants: list[tuple[str, dict[str, float], float]]) -> Screened:
        b = self._specs[self._names[0]]
        cols, names = [self.base_column], []
        lo, hi = [b.to_internal(b.lower) - self.u0[0]], [b.to_internal(b.upper) - self.u0[0]]
        for name, held, probe in secants:
            c = self.column(name, held, probe)
            if c is None:
                continue
            spec = self._specs[name]
            u_n = spec.to_internal(spec.default)
            u_lo, u_hi = spec.to_internal(spec.lower) - u_n, spec.to_internal(spec.upper) - u_n
            cols.append(c)
            names.append(name)
            lo.append(u_lo)
            hi.append(u_hi)
        a = np.column_stack(cols)
        r0 = self.r0
        sol = scipy.optimize.lsq_linear(a, -r0, bounds=(np.array(lo), np.array(hi)), method="bvls")
        res = r0 + a @ sol.x
        drop = float(r0 @ r0 - res @ res) - self.reference_drop
        start = dict(held_all)
        start[b.name] = b.from_internal(float(self.u0[0] + sol.x[0]))
        for name, d in zip(names, sol.x[1:]):
            spec = self._specs[name]
            start[name] = spec.from_internal(spec.to_internal(spec.default) + float(d))
        return Screened(tuple(terms), max(drop, 0.0), start)


class LinearScreen(Screen):
    """The linearisation of one data set at one base value, on the library model.

    ``model``: the library model (base parameter first, every candidate mechanism's parameters
    after, all neutral at their defaults); ``base_value``: the base parameter's fitted value (SI);
    ``places``: the order pairing without shapes (:attr:`DiagnosisData.places`); ``at``: other
    parameters' values (SI) to linearise at, e.g. a fitted single's, to predict a second mechanism;
    ``solves``: the diagnosis's shared eigen-solves (:attr:`DiagnosisData.solves`).
    Columns are computed on first use and kept.
    """

    def __init__(self, model: FEModel, measured, shapes, shape_sigma: Mapping | None, base_value: float, rotor, *,
                 places: Sequence[int] | None = None, at: Mapping[str, float] | None = None,
                 solves: SolveCache | None = None) -> None:
        self.model, self.rotor = model, rotor
        params = model.make_params()
        params[model.parameter_names[0]].set(value=base_value)
        for name, value in (at or {}).items():  # linearise at a fitted candidate (the next mechanism's gain)
            params[name].set(value=value)
        places = order_places(measured.labels) if places is None else tuple(places)
        n_modes = max(len(measured), max(places) + 1) + EXTRA_PAIRING_MODES
        self._evaluator = ModalEvaluator(model, n_modes, solve_cache=solves)
        self._specs = {p.name: p for p in model.parameters}
        self._names = tuple(model.parameter_names)
        self.u0 = np.array([p.to_internal(params[p.name].value) for p in model.parameters])
        tracker = MacTracker(self._evaluator, measured, shapes, stations=self._evaluator.stations) if shapes is not None else None
        pairing = (mac_pairing(self._evaluator.modes(self.u0), measured, shapes, self._evaluator.stations) if shapes is not None
                   else Pairing("given", places))
        self._measured, self._shapes, self._pairing = measured, shapes, pairing
        self._problem = fit_problem(model, measured, params, pairing, self._evaluator, shapes=shapes,
                                    shape_sigma=shape_sigma, pairer=tracker)
        self.r0 = self._problem.residual(self.u0)
        self.base_column = self._problem.jacobian(self.u0)[:, 0]
        self._columns: dict[tuple[str, tuple], np.ndarray | None] = {}
        self.memo = PredictionMemo()

    # ---------------------------------------------------------------- columns
    def column(self, name: str, held: Mapping[str, float], probe: float) -> np.ndarray | None:
        """Secant of the residual in parameter ``name``'s fit variable from its neutral value to
        ``probe`` (SI), the form's ``held`` values applied at both ends; ``None`` if a solve fails."""
        key = self._column_key(name, held, probe)
        if key not in self._columns:
            neutral = self._u_with(held)
            moved = self._u_with({**held, name: probe})
            i = self._names.index(name)
            step = moved[i] - neutral[i]
            try:
                r_neutral = self.r0 if np.array_equal(neutral, self.u0) else self._problem.residual(neutral)
                self._columns[key] = (self._problem.residual(moved) - r_neutral) / step if step != 0 else None
            except RotorIdError:
                self._columns[key] = None
        return self._columns[key]

    # ------------------------------------------------------------ held out
    def _rows_without(self, label: int) -> np.ndarray:
        """The residual rows of every measured mode but ``label`` (its frequency row and its shape rows)."""
        labels = list(self._measured.labels)
        keep = [i for i, lab in enumerate(labels) if lab != label]
        if self._shapes is not None:  # the shape rows as the residual lays them out (a normalising station has none)
            block = next(b for b in self._problem.blocks if hasattr(b, "shapes"))
            rows_label = block.at(self.u0).label_of_row
            keep.extend(len(labels) + np.flatnonzero(rows_label != label))
        return np.asarray(keep, dtype=int)

    def without(self, label: int, measured, shapes) -> "HeldOutScreen | None":
        """This linearisation for the data without mode ``label`` (``measured``, ``shapes``: that
        fold's), or ``None`` where it does not hold: with shapes, when the fold's modes would be
        paired otherwise at this point. Every column a screening of all families asks for must
        have been computed here first (:meth:`column`)."""
        if shapes is not None:
            fold = mac_pairing(self._evaluator.modes(self.u0), measured, shapes, self._evaluator.stations)
            kept = tuple(k for lab, k in zip(self._measured.labels, self._pairing.model_modes) if lab != label)
            if tuple(fold.model_modes) != kept:
                return None
        rows = self._rows_without(label)
        return HeldOutScreen(self.rotor, self.r0[rows], self.base_column[rows], self.u0.copy(), self._specs,
                             self._names, {k: (None if c is None else c[rows]) for k, c in self._columns.items()})


class HeldOutScreen(Screen):
    """A :class:`LinearScreen` of the whole data restricted to the rows of a held-out fold (plain
    data: it travels to a worker process). The point is the whole data's base fit, not the fold's:
    the linearisation is of the fold's residual at a nearby point (the fold's base optimum lies
    where the base column takes it), so its predicted drops are counted from what the base
    parameter alone gains there (``reference_drop``). Its columns are the whole data's, restricted:
    the frequency rows of a mode and, paired alike, its shape rows do not depend on the other modes.
    """

    def __init__(self, rotor, r0: np.ndarray, base_column: np.ndarray, u0: np.ndarray, specs: dict,
                 names: tuple[str, ...], columns: dict) -> None:
        self.rotor, self.r0, self.base_column, self.u0 = rotor, r0, base_column, u0
        self._specs, self._names, self._columns = dict(specs), tuple(names), dict(columns)
        self.memo = PredictionMemo()
        b = self._specs[self._names[0]]
        bounds = ([b.to_internal(b.lower) - u0[0]], [b.to_internal(b.upper) - u0[0]])
        sol = scipy.optimize.lsq_linear(base_column[:, None], -r0, bounds=bounds, method="bvls")
        res = r0 + base_column * sol.x[0]
        self.reference_drop = float(r0 @ r0 - res @ res)

    def column(self, name: str, held: Mapping[str, float], probe: float) -> np.ndarray | None:
        key = self._column_key(name, held, probe)
        if key not in self._columns:
            raise RuntimeError(f"the held-out screening has no column {key}: the whole data's screening did not compute it")
        return self._columns[key]
