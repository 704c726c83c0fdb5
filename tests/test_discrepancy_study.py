"""rotor_id.paper.discrepancy_study and .band: the band, stability bookkeeping, its table, the joint leave-one-out, the summary."""

from __future__ import annotations

import dataclasses
import re
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
import scipy.stats

from rotor_id.errors import InputError
from rotor_id.fleet.geometry import paper_geometry, uncertainty_geometry
from rotor_id.io import load_rotor
from rotor_id.paper.band import band_fields, paper_band, sample_band
from rotor_id.paper.tables import rotors_dir
from rotor_id.report.discrepancy_band import BAND_TABLE_HEADER, format_band_stability
from rotor_id.value_paths import get_value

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


def _row(rotor, model, variant, causes, *, kind=None, closest=None, best=None, alternatives=(), notes=(), key="k"):
    """A hand-made row (the bookkeeping under test never looks at the numbers)."""
    causes = tuple(causes)
    kind = kind or ("nominal" if variant == ds.NOMINAL_VARIANT else "layout" if variant in ("stepped", "uniform", "asymmetric") else "sample")
    return ds.DiagnosisRow(
        rotor=rotor, base_model=model, variant=variant, kind=kind, verdict="discrepancy" if causes else "consistent",
        causes=causes, alternatives=tuple(alternatives), forms={}, closest=closest,
        best_candidate=best or "+".join(sorted(causes)) or "none", best_candidate_key=key, estimates={},
        best_candidate_estimates={}, base_p_value=0.0, best_candidate_p_value=0.0, base_chi2=50.0, best_candidate_chi2=20.0,
        error_before_pct=5.0, error_after_pct=2.0, best_candidate_error_pct=2.0, heldout_error_before_pct=None,
        heldout_error_after_pct=None, candidates_searched=(), noise_model="1 %", notes=tuple(notes), seconds=1.0,
    )  # fmt: skip


U = ("unexplained",)


def test_tally_of_a_known_list():
    assert ds.tally(["b", "a", "c", "a", "b", "a"]) == (("a", 3), ("b", 2), ("c", 1))
    assert ds.tally(["y", "x"]) == (("x", 1), ("y", 1))  # ties by name
    assert ds.tally([]) == ()


def _band_rows():
    return [
        _row("A", "branched", "two_step", ["end_mass_left"], key="end_mass_left[rigid_body]"),
        _row("A", "branched", "stepped", ["end_mass_left"], key="end_mass_left[rigid_body]"),
        _row("A", "branched", "sample_1", ["end_mass_left"], key="end_mass_left[point_mass]"),
        _row("B", "branched", "two_step", U, closest="shaft_diameter_left"),
        _row("B", "branched", "stepped", ["core_shear"]), _row("B", "branched", "uniform", U, closest="shaft_diameter_left"),
        _row("B", "branched", "sample_1", U, closest="shaft_diameter_left"), _row("B", "branched", "sample_2", U, closest="core_length"),
        _row("C", "branched", "two_step", U, closest="shaft_modulus"),
    ]


def test_stability_counts_the_band_against_the_nominal():
    out = {s.rotor: s for s in ds.cause_stability(_band_rows())}
    a, b, c = out["A"], out["B"], out["C"]
    assert a.status == ds.STABLE and a.same_cause == 2 and a.n_band == 2 and a.share_same_cause == 1.0
    assert a.by_kind == (("layout", 1, 1), ("sample", 1, 1))
    assert a.same_form == 1  # sample_1 names end_mass_left as a point mass, the nominal as a rigid body
    assert b.same_form == 0  # the nominal names no cause
    assert b.status == ds.FLIPS and b.n_band == 4
    assert b.nominal.variant == "two_step" and b.nominal.cause == "unexplained"
    assert b.same_cause == 3 and b.share_same_cause == 0.75
    assert b.same_closest == 2  # uniform and sample_1 name shaft_diameter_left; stepped (core_shear) and sample_2 do not
    assert b.by_kind == (("layout", 1, 2), ("sample", 2, 2))
    assert b.tally == (("unexplained", 3), ("core_shear", 1))
    assert b.closest_tally == (("shaft_diameter_left", 2), ("core_length", 1))  # core_shear is named: no closest
    assert b.per_variant[0] == ("two_step", "unexplained") and len(b.per_variant) == 5
    assert c.status == "nominal only" and c.share_same_cause is None


def test_cause_label_is_order_free():
    assert ds._cause_label(("shaft_modulus", "core_mass")) == ds._cause_label(("core_mass", "shaft_modulus"))
    assert ds._cause_label(()) == "none"
    assert _row("A", "branched", "two_step", ("shaft_modulus", "core_mass")).cause == "core_mass+shaft_modulus"


def test_named_causes_counts_mechanisms_not_spurious_or_verdicts():
    rows = [_row("A", "branched", "two_step", U, best="end_mass_left+core_shear"), _row("B", "branched", "two_step", U, best="end_mass_left"),
            _row("C", "branched", "two_step", U, best="spurious_mode"), _row("D", "branched", "two_step", (), best="none"),
            _row("E", "equivalent", "two_step", U, best="shaft_modulus")]
    assert ds.named_causes(rows, "branched") == [("end_mass_left", 2), ("core_shear", 1)]
    closest = [_row("A", "branched", "two_step", U, closest="core_length"), _row("B", "branched", "two_step", ["core_mass"])]
    assert ds.named_causes(closest, key="closest") == [("core_length", 1)]


def test_geometry_material_notes_and_named():
    note = ("a geometry error of the drawing and a material property explain the data equally well "
            "(shaft_modulus vs shaft_diameter_left): the data do not choose between them")
    row = _row("A", "branched", "two_step", ["shaft_modulus"], notes=[note, "something else"])
    assert row.geometry_material_notes == (note,) and row.named
    assert not _row("A", "branched", "two_step", U).named and not _row("A", "branched", "two_step", ()).named


def _table(md: str) -> dict[tuple[str, str], list[str]]:
    lines = [line for line in md.splitlines() if line.startswith("| ")]
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    assert tuple(header) == BAND_TABLE_HEADER
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in lines[1:]]
    return {(r[0], r[1]): r for r in rows}


def test_band_table_shows_every_row():
    table = _table(format_band_stability(ds.cause_stability(_band_rows())))
    assert set(table) == {("A", "branched"), ("B", "branched"), ("C", "branched")}
    assert table[("A", "branched")][2:] == ["discrepancy", "end_mass_left (end_mass_left[rigid_body])", "none", "-",
                                            "2/2 (100 %) [layout 1/1 (100 %); sample 1/1 (100 %)]; "
                                            "same form and set-aside mode 1/2 (50 %)", "-", "end_mass_left 2", "-"]
    assert table[("B", "branched")][2:] == ["discrepancy", "unexplained", "none", "shaft_diameter_left",
                                            "3/4 (75 %) [layout 1/2 (50 %); sample 2/2 (100 %)]", "2/4 (50 %)",
                                            "unexplained 3, core_shear 1", "shaft_diameter_left 2, core_length 1"]
    assert table[("C", "branched")][6] == "no band run"


# ---------------------------------------------------------------- the band
def test_paper_band_names_its_fields_and_stays_inside_them():
    """The fields are the reconstruction's free choices (fleet.geometry.PAPER_PRIORS plus the rows that apply),
    each within 2 prior sd of the nominal assumption, the journal share one-sided from 0; every member inside."""
    expected = {"stepped_journal_fraction": (0.26, 0.54), "journal_diameter_share": (0.0, 0.3),
                "ring_length_over_phi_ch": (0.05, 0.15), "ring_outer_over_phi_ch": (0.92, 0.98),
                "stacking_factor": (0.94, 0.98), "slot_fraction": (0.33, 0.57), "slot_fill_factor": (0.82, 0.98),
                "steel_youngs_modulus_pa": (197e9, 213e9)}  # nominal -+ 2 x the sds of PAPER_PRIORS, by hand
    for name, extra in (("225IIP", {}), ("315IIP", {"axial_channel_yoke_fraction": (0.04, 0.16),
                                                     "l_ch_over_phi_ch_315iip": (1.29, 2.09)})):
        want = {**expected, **extra}
        fields = band_fields(paper_geometry(name))
        assert [f.name for f in fields] == list(want)
        for f in fields:
            assert (f.low, f.high) == pytest.approx(want[f.name], rel=1e-12)
            assert f.low <= f.nominal <= f.high
        n = 5
        band = paper_band(name, n)
        assert [m.label for m in band] == [f"sample_{i}" for i in range(1, n + 1)]
        for f in fields:
            v = np.array([m.values_map[f.name] for m in band])
            assert np.all((v >= f.low) & (v <= f.high))
            strata = np.floor((v - f.low) / (f.high - f.low) * n).astype(int)
            assert sorted(strata) == list(range(n))  # a Latin hypercube: one member per fifth of every range


def test_paper_band_members_are_the_reconstruction_at_their_values():
    """Each member's rotor carries its values (shaft modulus, ring length over phi_CH) and keeps Table 1's mass."""
    for m in paper_band("225IIP", 3):
        v = m.values_map
        assert m.rotor.material.youngs_modulus_pa == pytest.approx(v["steel_youngs_modulus_pa"], rel=1e-12)
        assert m.rotor.rings[0].length_m / m.rotor.core.outer_diameter_m == pytest.approx(v["ring_length_over_phi_ch"], rel=1e-12)
        assert m.rotor.total_mass_kg == pytest.approx(70.0, rel=1e-9)  # Table 1
    assert [m.values for m in paper_band("225IIP", 3)] == [m.values for m in paper_band("225IIP", 3)]  # fixed seed
    assert paper_band("225IIP", 3)[0].values != paper_band("225IIP", 3, seed=1)[0].values
    assert paper_band("225IIP", 0) == ()


def test_band_nominal_is_the_committed_rotor():
    """At the fields' nominal values (journal share 0) the reconstruction is the committed two_step file: the exact
    reference frequencies agree to rounding (the stepped shaft with equal diameters is the same beam)."""
    g = paper_geometry("250IVP")
    nominal = {f.name: f.nominal for f in band_fields(g)}
    rotor = g.rebuild([(nominal[p.name] - p.mean) / p.sd for p in g.priors])
    committed = load_rotor(rotors_dir() / "250IVP.toml")
    f_band = solve_reference(reference_truth(rotor, "branched", {"Kc": 5e10}), 4).frequencies_hz
    f_file = solve_reference(reference_truth(committed, "branched", {"Kc": 5e10}), 4).frequencies_hz
    assert f_band == pytest.approx(f_file, rel=1e-9)


def test_band_of_an_uncertainty_table():
    rotor = dataclasses.replace(load_rotor(rotors_dir() / "225IIP.toml"),
                                uncertainty={"core.mass_kg": 0.7, "shaft.segments.1.outer_diameter_m": 0.5e-3})
    fields = band_fields(uncertainty_geometry(rotor))
    assert [f.name for f in fields] == ["core.mass_kg", "shaft.segments.1.outer_diameter_m"]
    band = sample_band(uncertainty_geometry(rotor), 4, seed=3)
    for f in fields:
        assert f.nominal == get_value(rotor, f.name) and f.high - f.low == pytest.approx(4 * dict(rotor.uncertainty)[f.name])
        for m in band:
            value = get_value(m.rotor, f.name)
            assert f.low <= value <= f.high and value == pytest.approx(m.values_map[f.name], rel=1e-12)
    with pytest.raises(InputError, match="no uncertain geometry"):
        sample_band(uncertainty_geometry(load_rotor(rotors_dir() / "225IIP.toml")), 2)
    with pytest.raises(InputError, match="non-negative integer"):
        sample_band(uncertainty_geometry(rotor), -1)
    with pytest.raises(InputError, match="positive number of sds"):
        band_fields(uncertainty_geometry(rotor), k_sd=0.0)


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


@pytest.mark.slow  # 31 s of a worker under load 9 (the suite 4.7x its quiet time: ~7 s)
def test_diagnose_paper_rotors_rows_and_summary(table3):
    # on a one-process pool: the diagnosis job and its row cross a process boundary (pickled there and back),
    # the one test that runs diagnose_paper_rotors off this process (the study's own test runs it in process)
    with ProcessPoolExecutor(max_workers=1) as pool:
        rows = ds.diagnose_paper_rotors(models=("equivalent",), variants=("two_step",), rotors=("225IIP",), executor=pool)
    assert len(rows) == 1
    row = rows[0]
    assert row.rotor == "225IIP" and row.variant == ds.NOMINAL_VARIANT and row.kind == "nominal"
    # every mechanism that can exist on the rotor is searched, the geometry ones and ring_mass (225IIP has rings) included
    assert {"shaft_diameter_left", "shaft_diameter_right", "core_position", "core_length", "ring_mass",
            "spurious_mode"} <= set(row.candidates_searched)
    # the noise test, recomputed: chi-square upper tail with n_modes - 1 degrees of freedom, verdict at 5 %
    n_modes = len(table3["225IIP"])
    assert row.base_p_value == pytest.approx(scipy.stats.chi2.sf(row.base_chi2, n_modes - 1), rel=1e-9)
    assert (row.verdict == "discrepancy") == (row.base_p_value < 0.05)
    assert row.best_candidate_chi2 <= row.base_chi2  # a refit nests the base (or drops a residual): never a worse chi2
    if row.causes == ("unexplained",):  # the selection's own note names the closest refit by its key
        assert row.closest is not None and row.best_candidate == row.closest
        assert any(f"closest candidate {row.best_candidate_key} " in n for n in row.notes), (row.best_candidate_key, row.notes)
    else:
        assert row.closest is None
    md = ds.summary_section(rows)
    cells = next(line for line in md.splitlines() if line.startswith("| 225IIP |")).split("|")[2].strip()
    assert cells.startswith(row.cause)
    assert cells.endswith(f"{row.error_before_pct:.1f} -> {row.best_candidate_error_pct:.1f} %")
    assert "Over the reconstruction band" not in md  # no band run, no band table


def test_unknown_variant_rejected():
    with pytest.raises(InputError, match="unknown variant"):
        ds.diagnose_paper_rotors(variants=("nope",))


def test_summary_section_carries_the_band_table():
    rows = _band_rows()
    md = ds.summary_section(rows)
    banded = [s for s in ds.cause_stability(rows) if s.n_band > 0]
    assert format_band_stability(banded).rstrip("\n") in md
    assert "other shaft layouts of the reconstruction (stepped, uniform) and 2 members" in md  # what was run
    nominal_line = next(line for line in md.splitlines() if line.startswith("| B |"))
    assert nominal_line == "| B | unexplained [shaft_diameter_left]; FLIPS; 5.0 -> 2.0 % |"


@pytest.mark.slow  # the study of one rotor on the four layouts, and 3 + 3 + 2 diagnoses
def test_reproduce_discrepancy_carries_the_band_table(tmp_path, monkeypatch):
    """``reproduce(discrepancy=True)`` diagnoses the branched model over the layouts and DISCREPANCY_BAND_SAMPLES members."""
    from rotor_id.paper import reproduce as repro

    # Two band members instead of the default four (each a diagnosis with its held-out folds: 2 of the
    # 10 diagnoses saved). The bookkeeping checked below still fails when it is wrong: 2 members beside
    # 3 layouts tell a count taken from the wrong group apart as 4 did (3 != 2), members dropped or
    # counted twice give n_sample 0 or 4, not 2, and the total must be 3 + 2.
    monkeypatch.setattr(repro, "DISCREPANCY_BAND_SAMPLES", 2)
    # In this process (on a local pool of 2 the test took 153.7 s against 109.6 s here, -n 0 under load 6-8: each
    # worker imports the package and builds its own models); the diagnoses on a pool:
    # test_diagnose_paper_rotors_rows_and_summary, the study on a pool: tests/test_reproduce.py.
    files = repro.reproduce(tmp_path / "out", rotors=["225IIP"], discrepancy=True)
    md = files["summary.md"].decode()
    section = md[md.index("## Discrepancy diagnosis"):md.index("## Files")]
    nominal = [line for line in section.splitlines() if line.startswith("| 225IIP | ") and "| branched |" not in line]
    assert len(nominal) == 1 and nominal[0].count("|") == 5  # one cell per base model
    band = _table(section[section.index("| rotor | base model |"):])
    assert set(band) == {("225IIP", "branched")}
    m = re.fullmatch(r"(\d+)/(\d+) \(\d+ %\) \[layout (\d+)/(\d+) \(\d+ %\); sample (\d+)/(\d+) \(\d+ %\)\]"
                     r"(?:; same form and set-aside mode \d+/\d+ \(\d+ %\))?",
                     band[("225IIP", "branched")][6])
    assert m is not None
    same, n, same_layout, n_layout, same_sample, n_sample = map(int, m.groups())
    assert (n, n_layout, n_sample) == (3 + repro.DISCREPANCY_BAND_SAMPLES, 3, repro.DISCREPANCY_BAND_SAMPLES)
    assert same == same_layout + same_sample


def test_summary_section_shows_the_form_and_the_geometry_material_notes():
    note = "a geometry error of the drawing and a material property explain the data equally well (x vs y): ..."
    named = dataclasses.replace(_row("D", "branched", "two_step", ["contact_profile"], notes=[note]),
                                best_candidate_key="contact_profile[loose_ends]")
    md = ds.summary_section([named, _row("E", "branched", "two_step", U, closest="core_length")])
    assert "| D | contact_profile (contact_profile[loose_ends]); nominal only; 5.0 -> 2.0 % |" in md
    assert "| E | unexplained [core_length]; nominal only; 5.0 -> 2.0 % |" in md
    assert f"- D, branched, two_step: {note}" in md and "- E," not in md
