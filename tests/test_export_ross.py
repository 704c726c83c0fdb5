"""The ROSS export against ROSS itself (a peer code): free-free frequencies, file round trip, errors.

ROSS (``ross-rotordynamics``, the extra ``rotor_id[ross]``) solves its own
6-DOF-per-node model of the exported rotor; its lateral (bending) free-free
frequencies must match ``rotor-id modes`` within 1 % for the first four
bending modes, for every core model, on three bundled rotors. ROSS needs no
bearings for a free-free solve (``run_modal`` takes the state-space
eigenvalues; the rigid-body modes come out at zero): none are added, and the
rigid modes are dropped as modes below 1 Hz (every elastic mode here is above
15 Hz). At zero speed each bending frequency appears twice (the two lateral
planes); axial and torsional modes are left out as modes with less than half
of their eigenvector in the lateral DOFs.

Where the two differ and why (measured, printed by the test): the shaft
model agrees to 1e-8 relative, asserted (the same Timoshenko element, section by section);
rings hung off the core's end plate lose their mass-rotation coupling on a
one-beam ROSS rotor (up to 0.4 %), and the branched model's elastic layer is
lumped into node-to-node links (up to 0.7 % over Kc = 1e7..1e14 N/m).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from rotor_id.errors import InputError, ModelError
from rotor_id.export import rotordynamic_plan
from rotor_id.io import load_rotor
from rotor_id.modal.table import modes_table
from rotor_id.models import build_model

ROTORS_DIR = Path(__file__).resolve().parents[1] / "measurements" / "rotors"
ROTORS = ("225IIP", "400IIP", "560IIP")  # smallest, middle and largest of the bundled rotors
CORE_MODELS = ("equivalent", "unbranched", "branched", "api684")
#: The issue's acceptance bound for the first four bending modes.
TOLERANCE_PCT = 1.0


def _ross():
    """ROSS as the export imports it (:func:`rotor_id.export.ross.import_ross`), or the test skipped without the extra."""
    if importlib.util.find_spec("ross") is None:
        pytest.skip("ROSS export tests need the optional extra: pip install 'rotor_id[ross]'")
    from rotor_id.export.ross import import_ross

    return import_ross()


def ross_bending_hz(rotor, n_modes: int = 4) -> np.ndarray:
    """ROSS's own free-free lateral frequencies (its dense eigen-solve, as run_modal; see ``lateral_frequencies_hz``), Hz."""
    from rotor_id.export.ross import lateral_frequencies_hz

    return lateral_frequencies_hz(rotor, n_modes)


#: Every model on at least one rotor and every rotor with two models (the branched, coaxial export on
#: the smallest and the largest), 6 of the 15 pairs: a case (export, load, ROSS's free-free solve) costs 1-3 s
#: here, and the export's code path depends on the model, not on the rotor's numbers.
ROSS_CASES = (("225IIP", "equivalent"), ("225IIP", "branched"), ("400IIP", "unbranched"), ("400IIP", "shaft"),
              ("560IIP", "api684"), ("560IIP", "branched"))


def test_the_ross_cases_cover_every_model_and_rotor():
    assert {m for _, m in ROSS_CASES} == set(CORE_MODELS) | {"shaft"}
    assert {r for r, _ in ROSS_CASES} == set(ROTORS)


@pytest.mark.slow  # ROSS: ~7 s import once per process, then seconds per rotor
@pytest.mark.parametrize("rotor_name, model_name", ROSS_CASES)
def test_ross_free_free_frequencies_match_rotor_id_modes(rotor_name, model_name, tmp_path):
    _ross()
    from rotor_id.export.ross import export_ross, load_ross

    rotor = load_rotor(ROTORS_DIR / f"{rotor_name}.toml")
    ours = modes_table(rotor, model_name).frequencies_hz
    out = tmp_path / "rotor_ross.json"  # ROSS rewrites the file once per element: JSON is faster than TOML
    export_ross(build_model(rotor, model_name), None, out)
    loaded = load_ross(out)
    theirs = ross_bending_hz(loaded)
    diff_pct = 100.0 * (theirs / ours - 1.0)
    print(f"\nROSS vs rotor-id modes, {rotor_name} {model_name}: ours {np.round(ours, 2).tolist()} Hz, "
          f"ROSS {np.round(theirs, 2).tolist()} Hz, diff {np.round(diff_pct, 3).tolist()} %")
    assert theirs.size == 4
    if (rotor_name, model_name) == ("225IIP", "branched"):  # once (0.6 s), on the case its rounding differs most
        # the symmetric solve of ROSS's K and M (lateral_frequencies_hz) against ROSS's own run_modal(sparse=False)
        # solve, the state space: measured 9e-10 at most; a wrong matrix or mode would differ by > 1e-4
        from rotor_id.export.ross import ROSS_NUM_MODES, undamped_at_rest

        assert undamped_at_rest(loaded) and not undamped_at_rest(loaded, 100.0)
        evalues, _ = loaded._eigen(0.0, num_modes=ROSS_NUM_MODES, sparse=False)
        ross_hz = np.absolute(evalues) / (2.0 * np.pi)
        nearest = np.array([np.min(np.abs(ross_hz / f - 1.0)) for f in theirs])
        assert np.all(nearest < 1e-8), nearest
    bound = 1e-6 if model_name == "shaft" else TOLERANCE_PCT  # shaft: the same element, nothing approximated
    assert np.all(np.abs(diff_pct) < bound), diff_pct


class _Matrices:
    """A stand-in rotor with ROSS's matrix methods (K, M, C at a frequency) and its state-space solve, for the dispatch."""

    ndof = 6

    def __init__(self, k, m, c):
        self._k, self._m, self._c = (np.asarray(a, dtype=float) for a in (k, m, c))
        self.state_space_calls = 0

    def K(self, frequency):
        return self._k

    def M(self, frequency):
        return self._m

    def C(self, frequency):
        return self._c

    def _eigen(self, speed, num_modes, sparse):  # counted only: its values are not what the test checks
        self.state_space_calls += 1
        return 1j * np.sqrt(np.diag(self._k)), np.eye(2 * self.ndof, self.ndof, dtype=complex)


def test_lateral_frequencies_take_the_symmetric_solve_only_for_an_undamped_rotor_at_rest():
    """Independent of ROSS: K v = w^2 M v for an undamped, symmetric rotor at zero speed; ROSS's state-space solve otherwise."""
    from rotor_id.export.ross import lateral_frequencies_hz, undamped_at_rest

    # one node's 6 DOFs (ROSS's order x, y, z, alpha, beta, theta), unit masses, uncoupled: x and y at 10 Hz,
    # alpha and beta at 30 Hz (lateral), z at 50 Hz (axial) and theta at 70 Hz (torsional)
    k = np.diag((2.0 * np.pi * np.array([10.0, 10.0, 50.0, 30.0, 30.0, 70.0])) ** 2)
    m, c = np.eye(6), np.zeros((6, 6))
    rotor = _Matrices(k, m, c)
    assert undamped_at_rest(rotor) and not undamped_at_rest(rotor, 1.0)
    np.testing.assert_allclose(lateral_frequencies_hz(rotor), [10.0, 30.0], rtol=1e-12)  # z and theta are not lateral
    assert rotor.state_space_calls == 0
    for other in (_Matrices(k, m, c + 1e-3 * np.eye(6)), _Matrices(k + np.triu(np.ones((6, 6)), 1), m, c)):
        assert not undamped_at_rest(other)  # damped; non-symmetric stiffness (cross-coupled bearings)
        lateral_frequencies_hz(other)
        assert other.state_space_calls == 1


@pytest.mark.slow  # ROSS: ~7 s import once per process, then seconds per rotor
@pytest.mark.parametrize("kc", [1e7, 1e9, 1e13])
def test_branched_agrees_over_the_kc_range(kc, tmp_path):
    _ross()
    from rotor_id.export.ross import ross_rotor

    rotor = load_rotor(ROTORS_DIR / "225IIP.toml")  # the rotor with the largest layer-lumping error
    ours = modes_table(rotor, "branched", param=kc).frequencies_hz
    theirs = ross_bending_hz(ross_rotor(build_model(rotor, "branched"), [kc]))
    diff_pct = 100.0 * (theirs / ours - 1.0)
    print(f"\nROSS vs rotor-id modes, 225IIP branched Kc={kc:.0e}: diff {np.round(diff_pct, 3).tolist()} %")
    assert np.all(np.abs(diff_pct) < TOLERANCE_PCT), diff_pct


@pytest.mark.slow  # ROSS: ~7 s import once per process, then seconds per rotor
def test_one_beam_file_is_read_by_ross_rotor_load_and_keeps_the_matrices(tmp_path):
    rs = _ross()
    from rotor_id.export.ross import ross_rotor, save_ross

    rotor = load_rotor(ROTORS_DIR / "400IIP.toml")
    model = build_model(rotor, "unbranched")
    out = tmp_path / "r.toml"
    built = ross_rotor(model, [2.0e10])  # what export_ross builds and saves (the CLI test runs export_ross itself)
    save_ross(built, out)
    loaded = rs.Rotor.load(out)
    assert type(loaded).__name__ == "Rotor"
    np.testing.assert_allclose(loaded.K(0), built.K(0), rtol=1e-12, atol=1e-6)
    np.testing.assert_allclose(loaded.M(0), built.M(0), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(loaded.nodes_pos, model.node_x_m[: len(loaded.nodes_pos)], atol=1e-12)
    assert abs(loaded.m - model.total_mass_kg([2.0e10])) < 1e-9 * loaded.m


@pytest.mark.slow  # ROSS: ~7 s import once per process, then seconds per rotor
def test_branched_file_loads_as_a_coaxial_rotor_with_the_core_in_place(tmp_path):
    _ross()
    from rotor_id.export.ross import load_ross, save_ross, to_ross

    rotor = load_rotor(ROTORS_DIR / "225IIP.toml")
    model = build_model(rotor, "branched")
    out = tmp_path / "b.json"
    plan = rotordynamic_plan(model)
    built = to_ross(plan)  # what export_ross builds and saves (the free-free tests run export_ross itself)
    save_ross(built, out)
    loaded = load_ross(out)
    assert type(loaded).__name__ == "CoAxialRotor"
    np.testing.assert_allclose(loaded.K(0), built.K(0), rtol=1e-12, atol=1e-3)
    # every node where the plan puts it, the ring levers' end nodes aside: ROSS's CoAxialRotor
    # places a shorter-than-its-neighbour end element by its own rule (plots only; the matrices
    # above do not depend on positions)
    levers = {m.node for m in plan.masses}
    keep = [i for i in range(len(plan.node_x_m)) if i not in levers]
    np.testing.assert_allclose(np.asarray(loaded.nodes_pos)[keep], plan.node_x_m[keep], atol=1e-12)
    core_x = model.node_x_m[list(model.node_groups["core"])]
    assert core_x[0] == pytest.approx(rotor.core.start_m) and core_x[-1] == pytest.approx(rotor.core.end_m)


@pytest.mark.slow  # ROSS: ~7 s import once per process (whichever test of this file comes first)
def test_import_ross_leaves_ccp_and_coolprop_unimported():
    """ROSS's seal models' gas-state library (ccp, loading CoolProp) is not imported with ROSS (DEFERRED_MODULES)."""
    _ross()
    assert type(sys.modules["ccp"]).__name__ == "_DeferredModule", "ccp was imported before ROSS, or ROSS used it"
    assert "CoolProp" not in sys.modules


def test_a_deferred_module_is_imported_on_its_first_attribute(tmp_path, monkeypatch):
    """Independent of ROSS: ``import NAME`` binds the stand-in without running the module; its first attribute runs it."""
    from rotor_id.export.ross import _defer

    marker = tmp_path / "ran"
    (tmp_path / "rotor_id_toy_deferred.py").write_text(f"open({str(marker)!r}, 'a').write('x')\nVALUE = 42\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "rotor_id_toy_deferred", raising=False)
    stand_in = _defer("rotor_id_toy_deferred")
    try:
        import rotor_id_toy_deferred as toy  # noqa: PLC0415 - the import statement is what is tested

        assert toy is stand_in and not marker.exists()
        assert toy.VALUE == 42 and marker.read_text() == "x"
        assert sys.modules["rotor_id_toy_deferred"] is not stand_in and sys.modules["rotor_id_toy_deferred"].VALUE == 42
        assert toy.VALUE == 42 and marker.read_text() == "x"  # run once
        assert _defer("rotor_id_toy_deferred") is None  # imported already: left alone
    finally:
        sys.modules.pop("rotor_id_toy_deferred", None)
    assert _defer("rotor_id_no_such_module") is None and "rotor_id_no_such_module" not in sys.modules
    (tmp_path / "rotor_id_toy_broken.py").write_text("raise ImportError('a library of its own is missing')\n")
    broken = _defer("rotor_id_toy_broken")
    try:
        with pytest.raises(AttributeError, match="could not be imported.*a library of its own is missing"):
            broken.VALUE
        assert sys.modules["rotor_id_toy_broken"] is broken  # tried again on the next attribute
    finally:
        sys.modules.pop("rotor_id_toy_broken", None)


def test_sections_recover_the_real_geometry_and_materials():
    """Independent of ROSS: the section solve gives back the file's diameters and steel (cowper: also its G)."""
    rotor = load_rotor(ROTORS_DIR / "400IIP.toml")
    plan = rotordynamic_plan(build_model(rotor, "branched", shear_formula="cowper"))
    shaft, core = plan.shafts
    for s in shaft:
        seg = rotor.segment_at(float(plan.node_x_m[s.node]) + 0.5 * s.length_m)
        assert s.outer_diameter_m == pytest.approx(seg.outer_diameter_m, rel=1e-9)
        assert s.inner_diameter_m == pytest.approx(seg.inner_diameter_m, abs=1e-9)
        assert s.youngs_modulus_pa == pytest.approx(rotor.material.youngs_modulus_pa, rel=1e-9)
        assert s.shear_modulus_pa == pytest.approx(rotor.material.shear_modulus_pa, rel=1e-9)
        assert s.density_kg_m3 == pytest.approx(rotor.material.density_kg_m3, rel=1e-9)
    body = [s for s in core if s.density_kg_m3 > 1.0]  # the core beam, not the ring levers
    area = np.pi / 4 * (rotor.core.outer_diameter_m**2 - rotor.core_bore_m**2)
    for s in body:
        assert s.outer_diameter_m == pytest.approx(rotor.core.outer_diameter_m, rel=1e-9)
        assert s.inner_diameter_m == pytest.approx(rotor.core_bore_m, rel=1e-9)
        assert s.density_kg_m3 == pytest.approx(rotor.core.mass_kg / (rotor.core.length_m * area), rel=1e-9)
    assert len(core) == len(body) + len(rotor.rings)


def test_rotational_interface_is_refused():
    rotor = load_rotor(ROTORS_DIR / "225IIP.toml")
    model = build_model(rotor, "branched", extensions=("interface_rotation",))
    with pytest.raises(ModelError, match="rotations"):
        rotordynamic_plan(model, [5.1e10, 1e6])


def test_missing_ross_names_the_extra(monkeypatch):
    import sys

    from rotor_id.export import ross as export_ross_module

    monkeypatch.setitem(sys.modules, "ross", None)  # import ross now raises ImportError
    with pytest.raises(ModelError, match=r"pip install -e '\.\[ross\]'"):
        export_ross_module.import_ross()


def test_output_suffix_and_existing_file(tmp_path):
    from rotor_id.export.ross import save_ross

    with pytest.raises(InputError, match=r"\.toml or \.json"):
        save_ross(object(), tmp_path / "rotor.txt")
    existing = tmp_path / "r.toml"
    existing.write_text("keep")
    with pytest.raises(InputError, match="exists"):
        save_ross(object(), existing)
    assert existing.read_text() == "keep"


def test_export_refuses_the_target_before_building(tmp_path, monkeypatch):
    """An existing file or a wrong suffix is refused before any ROSS object is made (ROSS hidden: a build would fail)."""
    from rotor_id.export.ross import export_ross

    monkeypatch.setitem(sys.modules, "ross", None)
    model = build_model(load_rotor(ROTORS_DIR / "400IIP.toml"), "equivalent")
    existing = tmp_path / "r.json"
    existing.write_text("keep")
    with pytest.raises(InputError, match="exists"):
        export_ross(model, None, existing)
    with pytest.raises(InputError, match=r"\.toml or \.json"):
        export_ross(model, None, tmp_path / "r.txt")
    assert existing.read_text() == "keep" and not (tmp_path / "r.txt").exists()


# ------------------------------------------------------------------ the command line
def _fit_json(path, **overrides):
    import json

    data = {"rotor": "400IIP", "model": "branched", "parameters": [{"name": "Kc", "unit": "N/m"}],
            "values": [2.0e10], "converged": True, "at_bound": []}
    data.update(overrides)
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize(
    "overrides, field",
    [({"model": "unbranched"}, "model"), ({"rotor": "225IIP"}, "rotor"),
     ({"parameters": [{"name": "pt", "unit": "1"}]}, "parameters"), ({"values": [float("nan")]}, "values")],
)
def test_cli_fit_json_must_match_the_model_and_rotor(overrides, field, tmp_path, capsys):
    from rotor_id.cli import main

    fit = _fit_json(tmp_path / "fit.json", **overrides)
    out = tmp_path / "r.toml"
    code = main(["export-ross", str(ROTORS_DIR / "400IIP.toml"), "--model", "branched", "--fit", str(fit), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 3 and f"fit.json: {field}" in err, err
    assert not out.exists()


def test_cli_without_ross_names_the_extra_and_writes_nothing(monkeypatch, tmp_path, capsys):
    import sys

    from rotor_id.cli import main

    monkeypatch.setitem(sys.modules, "ross", None)
    out = tmp_path / "r.toml"
    code = main(["export-ross", str(ROTORS_DIR / "400IIP.toml"), "--model", "equivalent", "--out", str(out)])
    assert code == 4 and "pip install -e '.[ross]'" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow  # ROSS: ~7 s import once per process, then seconds per rotor
def test_cli_exports_the_fitted_value(tmp_path, capsys):
    _ross()
    from rotor_id.cli import main
    from rotor_id.export.ross import load_ross

    fit = _fit_json(tmp_path / "fit.json")
    out = tmp_path / "r.toml"
    args = ["export-ross", str(ROTORS_DIR / "400IIP.toml"), "--model", "branched", "--fit", str(fit), "--out", str(out)]
    assert main(args) == 0
    assert "Kc = 2e+10 N/m" in capsys.readouterr().out
    links = [b for b in load_ross(out).bearing_elements if b.n_link is not None]
    assert sum(float(b.kxx[0]) for b in links) == pytest.approx(2.0e10, rel=1e-12)  # the layer's total stiffness is Kc
    assert main(args) == 3 and "exists" in capsys.readouterr().err  # kept without --force
    assert main(args + ["--force"]) == 0
