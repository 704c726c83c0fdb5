"""The minimum of the paper's criterion (mean |relative error|) in the study: the kink shortcut
against scipy's bounded search it replaces where it applies.

The fits only give the per-mode values (the kinks) and a start: on the stated noise
(``noise_model="measured"``), as the study fits (rotor_id.paper.study).
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_id.fit import fit_rotor
from rotor_id.fit.evaluation import ModalEvaluator
from rotor_id.io import load_modes, load_rotor
from rotor_id.models import build_model
from rotor_id.paper.study import _kink_is_minimum, _min_mae
from rotor_id.paper.tables import modes_table3_path, rotor_file_stem, rotors_dir


@pytest.mark.parametrize(("rotor", "model"), [("225IIP", "equivalent"), ("355IIP(B)", "unbranched"),
                                              ("400IIP", "branched")])
def test_kink_shortcut_finds_the_bounded_searchs_minimum(rotor, model):
    """With the per-mode values as kinks, the minimum equals the one scipy's bounded search finds
    without them (its tolerance: 1e-9 of the range in u, measured ends within 1.3e-7 of the kink)."""
    measured = load_modes(modes_table3_path())[rotor]
    fe = build_model(load_rotor(rotors_dir() / f"{rotor_file_stem(rotor)}.toml"), model)
    res = fit_rotor(fe, measured, noise_model="measured")
    spec = fe.parameters[0]
    kinks = [(i, spec.to_internal(v)) for i, vals in enumerate(res.per_mode_values) for v in vals]
    u_fit = spec.to_internal(res.value)
    (lo,), (hi,) = ModalEvaluator(fe, len(measured)).bounds()
    grid = np.linspace(lo, hi, 61)
    u_kink, mae_kink = _min_mae(ModalEvaluator(fe, len(measured)), measured, u_fit, grid, kinks)
    u_search, mae_search = _min_mae(ModalEvaluator(fe, len(measured)), measured, u_fit, grid)
    assert any(u_kink == u for _, u in kinks)  # the shortcut applied
    assert u_kink == pytest.approx(u_search, abs=2e-7 * (hi - lo))
    assert mae_kink <= mae_search * (1.0 + 1e-12)  # the exact kink is no worse than the search's end
    assert mae_kink == pytest.approx(mae_search, rel=1e-6)


def test_a_kink_on_a_slope_is_not_a_minimum():
    """Where the other modes' errors pull harder than the kinked mode's, the criterion falls through
    the kink: not a minimum (checked against the criterion on either side)."""
    measured = load_modes(modes_table3_path())["225IIP"]
    fe = build_model(load_rotor(rotors_dir() / "225IIP.toml"), "equivalent")
    res = fit_rotor(fe, measured, noise_model="measured")
    spec = fe.parameters[0]
    ev = ModalEvaluator(fe, len(measured))
    f = np.asarray(measured.frequencies_hz, float)

    def mae(u):
        return float(np.mean(np.abs(ev.frequencies([u]) - f) / f))

    verdicts = []
    for i, vals in enumerate(res.per_mode_values):
        for v in vals:
            u, h = spec.to_internal(v), 1e-6
            local_min = mae(u) < mae(u - h) and mae(u) < mae(u + h)
            assert _kink_is_minimum(ev, f, u, i) == local_min
            verdicts.append(local_min)
    assert True in verdicts and False in verdicts  # both kinds of kink occur here
