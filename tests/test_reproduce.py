"""`rotor-id reproduce` end to end (nominal reconstruction only, to stay quick), and its all-or-nothing writing."""

from __future__ import annotations

import csv
import json

import pytest

from rotor_id.io.atomic import write_folder

from rotor_id.paper import reproduce as repro
from rotor_id.paper.tables import paper_rotor_names, table4

EXPECTED_FILES = {
    "summary.md", "table4_min_error.csv", "table5_parameters.csv", "table6_fixed_parameter.csv",
    "shared_values.csv", "error_curves.csv", "reconstruction_band.csv", "results.json",
    "figures/fig7_error_curves_equivalent.png", "figures/fig8_error_curves_unbranched.png",
    "figures/fig9_error_curves_branched.png", "figures/table4_comparison.png",
}


@pytest.fixture(scope="module")
def out_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro") / "out"
    out.mkdir()
    (out / "stale.txt").write_text("from an earlier run")
    repro.reproduce(out, band=False)
    return out


def test_reproduce_writes_every_file_and_replaces_the_folder_whole(out_dir):
    written = {str(p.relative_to(out_dir)) for p in out_dir.rglob("*") if p.is_file()}
    assert written == EXPECTED_FILES  # the stale file went with the old folder
    assert not list(out_dir.parent.glob(".out.*"))  # no temporary folders left behind


def test_table4_sits_beside_the_papers_numbers(out_dir):
    rows = list(csv.DictReader((out_dir / "table4_min_error.csv").open()))
    assert len(rows) == 3 * len(paper_rotor_names())
    t4 = table4()
    col = {"equivalent": "model01_pct", "unbranched": "model02_pct", "branched": "model03_pct"}
    for row in rows:
        assert float(row["paper_pct"]) == pytest.approx(getattr(t4[row["rotor"]], col[row["model"]]))
        # the minimum of the paper's criterion is never above its value at the least-squares optimum
        assert float(row["ours_min_pct"]) <= float(row["ours_lsq_fit_pct"]) + 1e-9


def test_every_least_squares_optimum_sits_at_its_curves_minimum(out_dir):
    record = json.loads((out_dir / "results.json").read_text())
    fits = record["fits"]
    assert len(fits) == 27
    assert all(f["optimum_check_ok"] for f in fits)
    assert all(f["converged"] for f in fits)


def test_minimax_worst_error_is_never_above_least_squares(out_dir):
    rows = {(r["model"], r["objective"]): r for r in csv.DictReader((out_dir / "shared_values.csv").open())}
    for model in ("equivalent", "unbranched", "branched"):
        assert float(rows[(model, "minimax")]["worst_abs_error_pct"]) <= float(rows[(model, "lsq")]["worst_abs_error_pct"]) + 1e-9


def test_summary_states_the_reconstruction_caveat(out_dir):
    text = (out_dir / "summary.md").read_text()
    assert "reconstructions" in text and "Where our numbers differ" in text


def test_a_failed_write_leaves_the_previous_results_untouched(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.md").write_text("previous results")
    # the second file cannot be written (its parent is a file): the set must not land
    broken = {"a.txt": b"1", "a.txt/b.txt": b"2"}
    with pytest.raises(OSError):
        write_folder(broken, out)
    assert (out / "summary.md").read_text() == "previous results"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_failed_study_writes_nothing(tmp_path, monkeypatch):
    def fail(*args, **kwargs):
        raise RuntimeError("simulated failure mid-run")

    monkeypatch.setattr(repro, "run_study", fail)
    with pytest.raises(RuntimeError, match="simulated"):
        repro.reproduce(tmp_path / "out", band=False)
    assert list(tmp_path.iterdir()) == []


def test_two_runs_give_identical_json_and_csv_files(out_dir, tmp_path):
    again = tmp_path / "again"
    repro.reproduce(again, band=False)
    compared = sorted(p.relative_to(out_dir) for p in out_dir.rglob("*") if p.suffix in {".json", ".csv", ".md"})
    assert len(compared) == 8  # six CSV tables, results.json, summary.md
    for rel in compared:
        assert (again / rel).read_bytes() == (out_dir / rel).read_bytes(), rel


def test_the_output_folder_may_not_hold_the_inputs(tmp_path):
    from rotor_id.errors import InputError
    from rotor_id.paper.tables import rotors_dir

    for forbidden in (rotors_dir(), rotors_dir().parent):
        with pytest.raises(InputError, match="would overwrite the input"):
            repro.reproduce(forbidden, band=False)
    assert (rotors_dir() / "225IIP.toml").is_file()
