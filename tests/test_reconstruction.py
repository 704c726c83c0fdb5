"""The nine reconstructed rotors: masses and ratios reproduced, committed files current, contradictions as documented."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import math
from pathlib import Path

import pytest

from rotor_id.errors import InputError, ModelError
from rotor_id.geometry import Rotor
from rotor_id.io.rotor_toml import load_rotor
from rotor_id.paper import consistency, reconstruction_files
from rotor_id.paper.reconstruction import (
    Assumptions,
    layout_variants,
    reconstruct,
    reconstruct_all,
    reconstruct_details,
)
from rotor_id.paper.reconstruction_files import l_ch_over_phi_ch_315iip_alternatives
from rotor_id.paper.tables import paper_rotor_names, rotor_file_stem, table1, table2

REPO = Path(__file__).resolve().parents[1]
ROTORS = REPO / "measurements" / "rotors"
NAMES = paper_rotor_names()
REL = 1e-9


def rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


def assert_same_rotor(a: Rotor, b: Rotor) -> None:
    """Equal rotors; floats to 1e-12 relative so a last-bit libm difference on another platform does not fail."""

    def walk(x, y, where):
        if dataclasses.is_dataclass(x):
            assert type(x) is type(y), where
            for f in dataclasses.fields(x):
                if f.compare:
                    walk(getattr(x, f.name), getattr(y, f.name), f"{where}.{f.name}")
        elif isinstance(x, tuple):
            assert len(x) == len(y), where
            for i, (u, v) in enumerate(zip(x, y)):
                walk(u, v, f"{where}[{i}]")
        elif isinstance(x, float):
            assert math.isclose(x, y, rel_tol=1e-12, abs_tol=1e-300), f"{where}: {x!r} != {y!r}"
        else:
            assert x == y, f"{where}: {x!r} != {y!r}"

    walk(a, b, a.name)


# ------------------------------------------------------------------ committed files
def test_committed_files_are_current(tmp_path):
    assert reconstruction_files.main(["--out", str(tmp_path)]) == 0
    committed = sorted(p.name for p in ROTORS.glob("*.toml"))
    assert committed == sorted(f"{rotor_file_stem(n)}.toml" for n in NAMES)
    assert sorted(p.name for p in tmp_path.glob("*.toml")) == committed
    for name in committed:
        fresh, old = load_rotor(tmp_path / name), load_rotor(ROTORS / name)
        assert_same_rotor(fresh, old)
        assert "Reconstruction, not a drawing" in old.note and "shaft layout two_step" in old.note
    assert load_rotor(ROTORS / "355IIP_A.toml").name == "355IIP(A)"


def test_cli_refuses_to_overwrite_and_prints_summary(tmp_path, capsys):
    assert reconstruction_files.main(["--out", str(tmp_path)]) == 0
    assert reconstruction_files.main(["--out", str(tmp_path)]) == 2
    assert "overwrite" in capsys.readouterr().err
    assert reconstruction_files.main(["--out", str(tmp_path), "--overwrite", "--layout", "stepped"]) == 0
    assert len(load_rotor(tmp_path / "225IIP.toml").segments) == 5
    assert reconstruction_files.main(["--summary"]) == 0
    assert "| 225IIP |" in capsys.readouterr().out


# ------------------------------------------------------------------ masses and ratios
@pytest.mark.parametrize("variant", list(layout_variants()))
@pytest.mark.parametrize("name", NAMES)
def test_masses_exact(name, variant):
    a = layout_variants()[variant]
    rec = reconstruct_details(name, a)
    rotor = rec.rotor
    core_and_rings = rotor.core.mass_kg + sum(r.mass_kg for r in rotor.rings)
    assert rel(rotor.total_mass_kg, table1()[name].mass_kg) < REL
    assert rel(core_and_rings / rotor.shaft_mass_kg, table2()[name].m_t_over_m_shaft) < REL
    assert rel(rotor.shaft_mass_kg, rec.m_shaft_kg) < REL
    assert len(rotor.rings) == 2 and rotor.rings[0].mass_kg == rotor.rings[1].mass_kg
    left = rotor.core.start_m
    right = rotor.shaft_length_m - rotor.core.end_m
    assert rel(left / (left + right), a.drive_end_fraction) < REL


@pytest.mark.parametrize("name", NAMES)
def test_ratios_reproduced(name):
    r, a = table2()[name], Assumptions()
    rec = reconstruct_details(name, a)
    rotor, core = rec.rotor, rec.rotor.core
    phi_e = rotor.core_bore_m
    assert phi_e == rec.phi_e_m
    # the seat under the core is phi_E over exactly L_CH; outside it the shaft is thinner
    seat = [s for s in rotor.segments if s.outer_diameter_m == phi_e]
    assert len(seat) == 1 and rel(seat[0].length_m, core.length_m) < REL
    assert all(s.outer_diameter_m < phi_e for s in rotor.segments if s is not seat[0])
    assert rel(core.outer_diameter_m / phi_e, r.phi_ch_over_phi_e) < REL
    assert rel(core.yoke_diameter_m / phi_e, r.phi_co_over_phi_e) < REL
    assert rel(core.length_m / rotor.shaft_length_m, r.l_ch_over_l_shaft) < REL
    expected_a = r.l_ch_over_phi_ch if r.l_ch_over_phi_ch else a.l_ch_over_phi_ch_315iip
    assert rel(core.length_m / core.outer_diameter_m, expected_a) < REL
    # not used, but implied by the ratios used: H_CO/R_E and the printed 'L_CH/phi_CO' read as L_CH/H_CH
    h_co_over_r_e = (core.yoke_diameter_m - phi_e) / phi_e
    assert abs(h_co_over_r_e - r.h_co_over_r_e) <= 0.01
    plate = core.length_m / ((core.outer_diameter_m - phi_e) / 2.0)
    assert abs(plate - r.l_ch_over_phi_co) <= 0.03
    # ring rule
    for ring in rotor.rings:
        assert rel(ring.outer_diameter_m, a.ring_outer_over_phi_ch * core.outer_diameter_m) < REL
        assert rotor.ring_inner_diameter_m(ring) == core.yoke_diameter_m
        assert rel(ring.length_m, a.ring_length_over_phi_ch * core.outer_diameter_m) < REL
        assert rel(ring.cg_offset_m, ring.length_m / 2.0) < REL
    assert rec.core_effective_density_kg_m3 < a.steel_density_kg_m3


def test_key_numbers():
    recs = {r.name: reconstruct_details(r.name) for r in reconstruct_all()}
    assert recs["225IIP"].phi_e_m == pytest.approx(0.0866, abs=5e-4)
    assert recs["225IIP"].l_ch_m == pytest.approx(0.192, abs=1e-3)
    for n in ("355IIP(A)", "355IIP(B)", "355IIP(C)"):  # three rotors of one frame share a core diameter
        assert recs[n].phi_ch_m == pytest.approx(0.360, abs=0.003)
    assert recs["315IIP"].phi_ch_m == pytest.approx(0.329, abs=0.001)


def test_stepped_and_uniform_layouts():
    v = layout_variants()
    st = reconstruct_details("400IIP", v["stepped"])
    d_j, d_end = st.outer_diameters_m
    assert rel(d_end, 0.85 * d_j) < REL and d_j < st.phi_e_m
    seg = st.rotor.segments
    assert [s.outer_diameter_m for s in seg] == [d_end, d_j, st.phi_e_m, d_j, d_end]
    assert rel(seg[1].length_m / (seg[0].length_m + seg[1].length_m), 0.4) < REL
    un = reconstruct_details("400IIP", v["uniform"])
    (d_u,) = un.outer_diameters_m
    assert len(un.rotor.segments) == 1 and un.rotor.core_bore_m == d_u
    assert d_u < un.phi_e_m  # keeping L_SHAFT and M_SHAFT forces a bore below phi_E
    assert un.rotor.core.mass_kg == reconstruct_details("400IIP").m_ch_kg


# ------------------------------------------------------------------ errors and assumptions
def test_errors_name_the_rotor_and_assumption():
    with pytest.raises(InputError, match="unknown rotor 'X'"):
        reconstruct("X")
    with pytest.raises(ModelError, match=r"355IIP\(C\): shaft_layout='stepped'.*exceed phi_E"):
        reconstruct("355IIP(C)", Assumptions(shaft_layout="stepped", stepped_end_diameter_ratio=0.3))
    with pytest.raises(ModelError, match=r"shaft_layout='two_step'.*exceed phi_E"):
        reconstruct_all(Assumptions(steel_density_kg_m3=1000.0))
    with pytest.raises(InputError, match="Assumptions.shaft_layout"):
        Assumptions(shaft_layout="conical")
    with pytest.raises(InputError, match="Assumptions.slot_fraction"):
        Assumptions(slot_fraction=1.5)


def test_every_assumption_has_a_docstring_line():
    tree = ast.parse(inspect.getsource(Assumptions))
    body = tree.body[0].body
    documented = {
        node.target.id
        for node, after in zip(body, body[1:])
        if isinstance(node, ast.AnnAssign) and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
    }
    assert documented == {f.name for f in dataclasses.fields(Assumptions)}


def test_315iip_alternatives():
    alts = l_ch_over_phi_ch_315iip_alternatives()
    assert alts["plate_height_column"] == pytest.approx(6.17 * 1.21 / 4.42)
    assert abs(Assumptions().l_ch_over_phi_ch_315iip - alts["plate_height_column"]) < 0.005  # nominal, rounded
    assert alts["median_of_others"] == 1.29
    assert alts["column_as_labelled"] == pytest.approx(4.69, abs=0.005)
    ratio = reconstruction_files.frame_size_ratio_2pole()
    assert 0.93 < ratio < 0.97
    rec = reconstruct_details("315IIP", Assumptions(l_ch_over_phi_ch_315iip=alts["frame_size"]))
    assert rel(rec.phi_ch_m, ratio * 0.315) < REL
    for value in alts.values():  # every documented alternative gives a valid rotor
        reconstruct("315IIP", Assumptions(l_ch_over_phi_ch_315iip=value))


# ------------------------------------------------------------------ Table 2 contradictions
def test_h_co_over_r_e_consistent_for_all_nine():
    checks = consistency.h_co_check()
    assert len(checks) == 9 and all(c.consistent for c in checks)


def test_l_ch_over_phi_co_column_is_l_ch_over_plate_height():
    checks = consistency.l_ch_over_phi_co_check()
    assert [c.name for c in checks] == [n for n in NAMES if n != "315IIP"]
    assert not any(c.consistent_as_labelled for c in checks)  # as labelled: wrong for every rotor
    assert all(c.consistent_as_plate_height for c in checks)  # as L_CH/((phi_CH - phi_E)/2): right for all eight
    by_name = {c.name: c for c in checks}
    assert by_name["225IIP"].implied_as_labelled == pytest.approx(1.42, abs=0.005)
    cands = consistency.l_ch_over_phi_co_candidates()
    fits = [label for label, (lo, hi) in cands.items() if 0.99 < lo and hi < 1.01]
    assert fits == ["L_CH/H_CH, H_CH = (phi_CH - phi_E)/2"]


def test_uniform_phi_e_shaft_would_need_cores_denser_than_steel():
    checks = {c.name: c for c in consistency.uniform_shaft_check()}
    for c in checks.values():
        assert c.solid_steel_bound == pytest.approx((table2()[c.name].phi_ch_over_phi_e ** 2 - 1) * table2()[c.name].l_ch_over_l_shaft)
    over = [n for n, c in checks.items() if c.exceeds_solid_steel]
    assert over == ["355IIP(B)", "355IIP(C)", "315IIP", "400IIP", "450IVP", "560IIP"]
    # the other three need 97-99 % of solid steel, above what laminations with bars reach (the model gives < 81 %)
    assert all(checks[n].density_over_steel > 0.96 for n in ("225IIP", "250IVP", "355IIP(A)"))
    for n in ("225IIP", "250IVP", "355IIP(A)"):
        assert reconstruct_details(n).core_effective_density_kg_m3 / 7850.0 < 0.81


def test_readme_tables_are_current():
    readme = (REPO / "measurements" / "README.md").read_text(encoding="utf-8")
    for line in (reconstruction_files.summary_markdown() + reconstruction_files.contradictions_markdown()).splitlines():
        if line.strip():
            assert line in readme, f"measurements/README.md lacks (regenerate with --summary): {line}"
