"""What a held-out fold no longer computes, against the fold computing it.

The data: tests/test_discrepancy_heldout_reuse.py's (the exact reference solver of 225IIP, no FE code,
with a 0.5 kg rigid body hidden at the left end in the reference's own terms; 4 frequencies with 0.3 %
noise stated, with and without shapes at 9 stations, 2 % noise stated).

- **No linearisation without a refit to start**: a fold of four frequencies-only modes keeps three, so
  no pair of mechanisms (the base parameter and at least two more) and no mechanism with a mode set aside
  keeps a degree of freedom for the noise test; the forward step's and the set-aside mode's
  linearisations, which only start such refits, are not made. The folds' results are the same, float for
  float, as with every linearisation made (the guard disabled); the fold made some then, none now (the
  fold of mode 1, which reaches the pairs; the others left out for time).
- **No second restart from the end plates**: a lost contact zone the whole data's selection refitted
  again from a zone at each end plate is not refitted from them again in a fold, whose first start is
  the whole data's result of those restarts: with shapes the folds' results are the same float for float
  as with the restarts made again, and the folds made one each then, none now (two folds, for time).
- **Nothing chosen, nothing searched**: when the whole data is ``unexplained`` (here a stiffer shaft the
  only candidate: it does not explain an end body), the diagnosis keeps the base, and each fold fits the
  base alone: the errors before are the full search's to the last bit, after = before, and no fold
  searched (its causes ``()``); the full search names the shaft modulus in one fold, whose held-out error
  after is then worse than before (2.31 % against 0.75 %).
- **No model built twice**: the CLI names its parameters by the error budget's base from the diagnosis's
  models, not by a build of its own.
"""

from __future__ import annotations

import dataclasses

import pytest

from rotor_id.discrepancy import pairs, selection
from rotor_id.discrepancy.diagnose import _families
from rotor_id.discrepancy.heldout import nested_heldout
from rotor_id.discrepancy.selection import select
from test_discrepancy_heldout_reuse import _data


def _whole(with_shapes: bool):
    data = _data(with_shapes)
    families = _families(data.rotor, "branched", None)
    whole = select(data, families, True)
    assert whole.verdict == "discrepancy" and whole.chosen is not None
    return data, families, whole, whole.chosen.excluded_modes


@pytest.mark.slow
def test_folds_make_no_linearisation_that_no_refit_could_use(monkeypatch):
    data, families, whole, skip = _whole(False)
    skip = tuple(skip) + (2, 3, 4)  # the fold of mode 1 alone (for time): it reaches the pairs
    lean = nested_heldout(data, families, True, skip, whole=whole)
    assert lean.labels == (1,) and lean.fold_causes == (("unexplained",),)
    assert lean.fold_linearisations == (0,)
    for module in (pairs, selection):  # every linearisation made, as before the guard
        monkeypatch.setattr(module, "degrees_left", lambda *args: 1)
    full = nested_heldout(data, families, True, skip, whole=whole)
    assert full.fold_linearisations[0] > 0
    assert dataclasses.replace(full, fold_linearisations=lean.fold_linearisations) == lean


@pytest.mark.slow
def test_folds_do_not_restart_what_the_whole_data_restarted():
    data, families, whole, skip = _whole(True)
    assert "contact_profile[lost_zone]" in whole.restarted
    skip = tuple(skip) + (2, 3)  # two folds (for time)
    lean = nested_heldout(data, families, True, skip, whole=whole)
    full = nested_heldout(data, families, True, skip, whole=dataclasses.replace(whole, restarted=frozenset()))
    assert lean.fold_restarts == (0, 0) and lean.labels == (1, 4)
    assert min(full.fold_restarts) >= 1
    assert dataclasses.replace(full, fold_restarts=lean.fold_restarts) == lean


def test_folds_of_an_unexplained_diagnosis_fit_the_base_alone():
    data = _data(False)
    families = ("shaft_modulus",)
    whole = select(data, families, False)
    assert whole.causes == ("unexplained",)
    lean = nested_heldout(data, families, False, whole=whole)
    full = nested_heldout(data, families, False)  # no whole selection given: every fold searches
    assert lean.labels == full.labels and len(lean.labels) == 4
    assert lean.fold_causes == ((),) * 4 and all(c for c in full.fold_causes)
    assert lean.errors_before_pct == full.errors_before_pct
    assert lean.errors_after_pct == lean.errors_before_pct
    named = [i for i, c in enumerate(full.fold_causes) if c == ("shaft_modulus",)]
    assert named and all(full.errors_after_pct[i] > full.errors_before_pct[i] for i in named)


def test_the_cli_builds_no_model_the_diagnosis_has_not(tmp_path, monkeypatch, capsys):
    """``rotor-id diagnose`` takes the base model it names its parameters by from the models the diagnosis
    built (the error budget's base, the same spec), not a build of its own: a direct build fails here.
    The frequencies: the exact reference's of 225IIP at Kc = 8e10 N/m perturbed by +0.4, -0.5, +0.3 and
    -0.2 % with 0.5 % stated (the diagnose docstring's example: consistent)."""
    import rotor_id.models
    from rotor_id.cli import main
    from rotor_id.paper.tables import rotors_dir

    modes = tmp_path / "modes.csv"
    modes.write_text("rotor,mode,frequency_hz,std_hz\n" + "".join(
        f"225IIP,{k},{f},{0.005 * f}\n" for k, f in enumerate((510.8, 934.3, 2614.8, 2794.1), 1)), encoding="utf-8")

    def no_build(*args, **kwargs):
        raise AssertionError("the CLI built a model of its own")

    monkeypatch.setattr(rotor_id.models, "build_model", no_build)
    assert main(["diagnose", str(rotors_dir() / "225IIP.toml"), str(modes)]) == 0
    assert "verdict: CONSISTENT" in capsys.readouterr().out
