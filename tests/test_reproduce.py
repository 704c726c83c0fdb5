"""`rotor-id reproduce` end to end, and its all-or-nothing writing.

The README's main job (its first bash block, ``rotor-id reproduce --out reproduce_out``: the whole
study with the reconstruction band, about a minute on 2 cores) runs once, as a user runs it: a
subprocess in a fresh folder holding a clone's data (module fixture); the tests below read what it
wrote. The determinism check runs a two-rotor study twice, in this process and on a process pool.
"""

from __future__ import annotations

import csv
import json
import re
import shutil

import pytest

from readme_blocks import MAIN_JOB, ROOT, run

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
    """The folder the README's main job wrote, run as written in a fresh folder (a stale file left in its output)."""
    work = tmp_path_factory.mktemp("repro")
    shutil.copytree(ROOT / "measurements", work / "measurements")  # a clone's data, in a fresh folder
    out = work / "reproduce_out"
    assert "--out reproduce_out" in MAIN_JOB, MAIN_JOB
    out.mkdir()
    (out / "stale.txt").write_text("from an earlier run")
    done = run(MAIN_JOB, work, shell=True)
    assert done.stdout.strip(), MAIN_JOB
    return out


@pytest.mark.slow  # the README's main job (module fixture)
def test_reproduce_writes_every_file_and_replaces_the_folder_whole(out_dir):
    written = {str(p.relative_to(out_dir)) for p in out_dir.rglob("*") if p.is_file()}
    assert written == EXPECTED_FILES  # the stale file went with the old folder
    assert not list(out_dir.parent.glob(f".{out_dir.name}.*"))  # no temporary folders left behind


@pytest.mark.slow  # the README's main job (module fixture)
def test_table4_sits_beside_the_papers_numbers(out_dir):
    rows = list(csv.DictReader((out_dir / "table4_min_error.csv").open()))
    assert len(rows) == 3 * len(paper_rotor_names())
    t4 = table4()
    col = {"equivalent": "model01_pct", "unbranched": "model02_pct", "branched": "model03_pct"}
    for row in rows:
        assert float(row["paper_pct"]) == pytest.approx(getattr(t4[row["rotor"]], col[row["model"]]))
        # the minimum of the paper's criterion is never above its value at the least-squares optimum
        assert float(row["ours_min_pct"]) <= float(row["ours_lsq_fit_pct"]) + 1e-9


@pytest.mark.slow  # the README's main job (module fixture)
def test_every_least_squares_optimum_sits_at_its_curves_minimum(out_dir):
    record = json.loads((out_dir / "results.json").read_text())
    fits = record["fits"]
    # 9 rotors x 3 models on each reconstruction variant (the nominal and the band's shaft layouts)
    assert len(fits) == 27 * len(record["variants"]) and len(record["variants"]) > 1
    assert all(f["converged"] for f in fits)
    nominal = [f for f in fits if f["variant"] == repro.NOMINAL_VARIANT]
    assert len(nominal) == 27 and all(f["optimum_check_ok"] for f in nominal)
    # on the band's other layouts a fit may stop at a bound (uniform 225IIP branched reaches Kc's upper
    # bound, the rigid link): there the curve's minimum is the bound, not an interior optimum to check
    assert all(f["optimum_check_ok"] for f in fits if f["at_bound"] is None)


@pytest.mark.slow  # the README's main job (module fixture)
def test_minimax_worst_error_is_never_above_least_squares(out_dir):
    rows = {(r["model"], r["objective"]): r for r in csv.DictReader((out_dir / "shared_values.csv").open())}
    for model in ("equivalent", "unbranched", "branched"):
        assert float(rows[(model, "minimax")]["worst_abs_error_pct"]) <= float(rows[(model, "lsq")]["worst_abs_error_pct"]) + 1e-9


@pytest.mark.slow  # the README's main job (module fixture)
def test_summary_table4_agrees_with_the_csv(out_dir):
    """The Markdown summary and the CSV come from one result: every 'ours [band]' cell matches the CSV row."""
    csv_rows = {(r["rotor"], r["model"]): r for r in csv.DictReader((out_dir / "table4_min_error.csv").open())}
    text = (out_dir / "summary.md").read_text()
    table = text.split("## Table 4")[1].split("\n## ")[0]
    lines = [line for line in table.splitlines() if line.startswith("| ") and not line.startswith("| rotor")]
    assert [line.split("|")[1].strip() for line in lines] == list(paper_rotor_names())
    for line in lines:
        cells = [c.strip() for c in line.strip("|").split("|")]
        for model, (paper, ours) in zip(("equivalent", "unbranched", "branched"), zip(cells[1::2], cells[2::2])):
            row = csv_rows[(cells[0], model)]
            value, low, high = map(float, re.fullmatch(r"([\d.]+) \[([\d.]+), ([\d.]+)\]", ours).groups())
            assert float(paper) == pytest.approx(float(row["paper_pct"]), abs=0.05)
            assert value == pytest.approx(float(row["ours_min_pct"]), abs=0.05)
            assert (low, high) == (pytest.approx(float(row["band_low_pct"]), abs=0.05),
                                   pytest.approx(float(row["band_high_pct"]), abs=0.05))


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

    monkeypatch.setattr(repro, "run_studies", fail)
    with pytest.raises(RuntimeError, match="simulated"):
        repro.reproduce(tmp_path / "out", band=False)
    assert list(tmp_path.iterdir()) == []


def test_two_runs_give_identical_files_in_process_and_on_a_pool_with_a_further_section(tmp_path):
    """A two-rotor study twice, in this process and on a pool of 2, gives the same files byte for byte.

    Both runs are passed one further section (how ``--fleet`` reaches the summary without the paper
    layer importing the fleet's): it is run once per study, on the study's executor (none in
    process, the pool of ``workers=2`` on the pool), and its Markdown goes before the list of files.
    """
    two = ("225IIP", "560IIP")
    serial, pooled = tmp_path / "serial", tmp_path / "pooled"
    seen = []

    def section(*, executor):
        seen.append(executor)
        return "## A further study\n\nits text\n"

    files = repro.reproduce(serial, band=False, rotors=two, sections=[section])
    repro.reproduce(pooled, band=False, rotors=two, workers=2, sections=[section])
    assert len(seen) == 2 and seen[0] is None and seen[1] is not None
    summary = files["summary.md"].decode()
    assert summary.index("## A further study\n\nits text\n") < summary.index("## Files")
    assert (serial / "summary.md").read_bytes() == files["summary.md"]
    compared = sorted(p.relative_to(serial) for p in serial.rglob("*") if p.suffix in {".json", ".csv", ".md"})
    assert len(compared) == 8  # six CSV tables, results.json, summary.md
    for rel in compared:
        assert (pooled / rel).read_bytes() == (serial / rel).read_bytes(), rel
    fits = json.loads((serial / "results.json").read_text())["fits"]
    assert sorted({f["rotor"] for f in fits}) == sorted(two) and len(fits) == 6


def test_an_unknown_rotor_is_refused(tmp_path):
    from rotor_id.errors import InputError

    with pytest.raises(InputError, match="unknown rotor.*'999XX'.*225IIP"):
        repro.reproduce(tmp_path / "out", band=False, rotors=("225IIP", "999XX"))
    assert list(tmp_path.iterdir()) == []


def test_the_output_folder_may_not_hold_the_inputs(tmp_path):
    from rotor_id.errors import InputError
    from rotor_id.paper.tables import rotors_dir

    for forbidden in (rotors_dir(), rotors_dir().parent):
        with pytest.raises(InputError, match="would overwrite the input"):
            repro.reproduce(forbidden, band=False)
    assert (rotors_dir() / "225IIP.toml").is_file()


@pytest.mark.slow  # the README's main job (module fixture)
def test_summary_names_the_measured_frequencies_above_the_physical_ceiling(out_dir):
    """225IIP's first measured mode, 688 Hz, lies above its bonded-steel ceiling (tests/test_core_limits.py)."""
    text = (out_dir / "summary.md").read_text()
    section = text.split("## The physical ceiling")[1].split("\n## ")[0]
    row = next(line for line in section.splitlines() if line.startswith("| 225IIP |"))
    assert row.split("|")[5].strip().startswith("mode 1")


def test_reproduce_fleet_on_the_command_line_passes_the_fleet_section(tmp_path, monkeypatch, capsys):
    from rotor_id.cli import main
    from rotor_id.fleet.paper_study import reproduce_section

    calls = []

    def fake(out, **kwargs):
        calls.append(kwargs["sections"])
        return {"summary.md": b"## Table 4\n"}

    monkeypatch.setattr(repro, "reproduce", fake)
    assert main(["reproduce", "--out", str(tmp_path / "a"), "--fleet"]) == 0
    assert main(["reproduce", "--out", str(tmp_path / "b")]) == 0
    assert [list(c) for c in calls] == [[reproduce_section], []]
