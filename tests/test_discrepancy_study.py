"""rotor_id.paper.discrepancy_study: stability bookkeeping, the joint extended leave-one-out, the summary."""

from __future__ import annotations

import pytest
import scipy.stats

from rotor_id.io import load_modes
from rotor_id.io.modes_csv import MeasuredModes
from rotor_id.paper import discrepancy_study as ds
from rotor_id.paper.reconstruction import reconstruct_all
from rotor_id.paper.tables import modes_table3_path
from rotor_id.reference import solve_reference
from rotor_id.reference.mechanisms import with_shaft_modulus
from rotor_id.synthetic import reference_truth

TWO = ("225IIP", "250IVP")


@pytest.fixture(scope="module")
def two_rotors():
    return [r for r in reconstruct_all() if r.name in TWO]


@pytest.fixture(scope="module")
def table3():
    return load_modes(modes_table3_path())


def _row(rotor, model, variant, cause, best=None):
    return {"rotor": rotor, "base_model": model, "variant": variant, "cause": cause,
            "best_candidate": best or cause, "error_before_pct": 5.0, "best_candidate_error_pct": 2.0}


def test_stability_flips_stable_and_nominal_only():
    rows = [
        _row("A", "branched", "two_step", "end_mass"), _row("A", "branched", "stepped", "end_mass"),
        _row("A", "branched", "uniform", "end_mass"),
        _row("B", "branched", "two_step", "end_mass"), _row("B", "branched", "stepped", "core_shear"),
        _row("C", "branched", "two_step", "unexplained", "shaft_modulus"),
    ]
    out = {(s["rotor"], s["base_model"]): s for s in ds.cause_stability(rows)}
    assert out[("A", "branched")]["status"] == ds.STABLE and out[("A", "branched")]["cause"] == "end_mass"
    assert out[("B", "branched")]["status"] == ds.FLIPS and out[("B", "branched")]["cause"] is None
    assert out[("B", "branched")]["per_variant"] == {"two_step": "end_mass", "stepped": "core_shear"}
    assert out[("C", "branched")]["status"] == "nominal only"
    # the best candidate is compared on request
    best = {s["rotor"]: s for s in ds.cause_stability(rows, key="best_candidate")}
    assert best["C"]["nominal"] == "shaft_modulus"


def test_cause_label_is_order_free():
    assert ds._cause_label(("shaft_modulus", "core_mass")) == ds._cause_label(("core_mass", "shaft_modulus"))
    assert ds._cause_label(()) == "none"


def test_named_causes_counts_mechanisms_not_spurious_or_verdicts():
    rows = [_row("A", "branched", "two_step", "x", "end_mass_left+core_shear"), _row("B", "branched", "two_step", "x", "end_mass_left"),
            _row("C", "branched", "two_step", "x", "spurious_mode"), _row("D", "branched", "two_step", "x", "none"),
            _row("E", "equivalent", "two_step", "x", "shaft_modulus")]
    assert ds.named_causes(rows, "branched") == [("end_mass_left", 2), ("core_shear", 1)]


def test_joint_extended_at_neutral_equals_one_parameter_joint_lsq(two_rotors, table3):
    """Holding the extension parameter at its neutral value must reproduce calibrate(..., 'lsq').leave_one_out."""
    ref = ds.joint_lsq_leave_one_out("branched", two_rotors, table3)
    held = ds.joint_extended_leave_one_out("branched", "shaft_modulus", two_rotors, table3, hold_extension_at=1.0)
    none = ds.joint_extended_leave_one_out("branched", None, two_rotors, table3)
    assert set(held.per_rotor) == set(TWO) == set(ref)
    for name in TWO:
        assert held.per_rotor[name] == pytest.approx(ref[name], rel=1e-4)
        assert none.per_rotor[name] == pytest.approx(ref[name], rel=1e-4)


def test_joint_extended_recovers_shared_values_on_synthetic_data(two_rotors):
    """Noise-free data from the exact reference (no FE code, not the extension's modifier): the branched rotor at
    Kc = 3e10 N/m with the shaft's E and G times 1.12 (shared). Each held-out rotor is predicted to the fitted FE
    model's mesh bias against the exact truth, and the shared values are recovered to it.

    Tolerances found by running the case (measured: held-out mean |error| 0.036 % and 0.040 %, factor 1.1176 and
    1.1192, Kc 2.98e10 and 2.94e10): the default mesh's bias (0.1 to 0.3 % in frequency, Kc more sensitive) bounds them.
    """
    truth = {"Kc": 3e10, "shaft_modulus_factor": 1.12}
    measured = {}
    for r in two_rotors:
        ref = with_shaft_modulus(reference_truth(r, "branched", {"Kc": truth["Kc"]}), truth["shaft_modulus_factor"])
        f = solve_reference(ref, 4).frequencies_hz
        measured[r.name] = MeasuredModes(rotor=r.name, labels=(1, 2, 3, 4), frequencies_hz=f)
    res = ds.joint_extended_leave_one_out("branched", "shaft_modulus", two_rotors, measured)
    print(f"\nexact truth: held-out error % {res.per_rotor}; values {res.values}")
    assert res.parameters == ("Kc", "shaft_modulus_factor")
    assert len(res.per_rotor) == 2
    for name in TWO:
        assert res.per_rotor[name] < 0.1
        assert res.values[name]["shaft_modulus_factor"] == pytest.approx(1.12, rel=5e-3)
        assert res.values[name]["Kc"] == pytest.approx(3e10, rel=5e-2)


def test_diagnose_paper_rotors_rows_and_summary(table3):
    rows = ds.diagnose_paper_rotors(models=("equivalent",), variants=("two_step",), rotors=("225IIP",))
    assert len(rows) == 1
    row = rows[0]
    assert row["rotor"] == "225IIP" and row["variant"] == ds.NOMINAL_VARIANT
    # the noise test, recomputed: chi-square upper tail with n_modes - 1 degrees of freedom, verdict at 5 %
    n_modes = len(table3["225IIP"])
    assert row["base_p_value"] == pytest.approx(scipy.stats.chi2.sf(row["base_chi2"], n_modes - 1), rel=1e-9)
    assert (row["verdict"] == "discrepancy") == (row["base_p_value"] < 0.05)
    assert row["best_candidate_error_pct"] <= row["error_before_pct"]  # a refitted candidate never fits worse
    md = ds.summary_section(rows)
    cells = next(line for line in md.splitlines() if line.startswith("| 225IIP |")).split("|")[2].strip()
    assert cells.startswith(row["cause"])
    assert cells.endswith(f"{row['error_before_pct']:.1f} -> {row['best_candidate_error_pct']:.1f} %")


def test_unknown_variant_rejected():
    with pytest.raises(ValueError, match="unknown variant"):
        ds.diagnose_paper_rotors(variants=("nope",))
