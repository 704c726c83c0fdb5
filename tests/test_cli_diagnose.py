"""``rotor-id diagnose``: JSON schema, verdicts on synthetic data, MAC/COMAC, figures, exit codes."""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
from pathlib import Path

import numpy as np
import pytest

import rotor_id
from rotor_id.cli import main
from rotor_id.modal.shapes import compare_shapes
from rotor_id.io import load_rotor, load_shapes
from rotor_id.models import build_model
from rotor_id.reference.mechanisms import with_end_body
from rotor_id.synthetic import reference_truth, synthesize

ROOT = Path(__file__).resolve().parent.parent
R225 = ROOT / "measurements" / "rotors" / "225IIP.toml"
FIGURES = ("residuals.png", "per_mode_values.png", "mode_shapes.png")
REQUIRED = {
    "verdict": str,
    "causes": list,
    "alternatives": list,
    "estimates": dict,
    "excluded_modes": list,
    "error_before_pct": float,
    "error_after_pct": float,
    "heldout_error_before_pct": (float, type(None)),
    "heldout_error_after_pct": (float, type(None)),
    "residuals_sigma": list,
    "per_mode_values": list,
    "base_p_value": float,
    "noise_model": str,
    "notes": list,
    "closest": (str, type(None)),
    "uses_shapes": bool,
    "forms": dict,
    "mode_labels": list,
    "rotor_id_version": str,
    "inputs": dict,
}


def run(*argv: object) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _write(test, name: str, folder: Path) -> tuple[Path, Path]:
    """The synthetic test as a modes CSV (with std_hz) and a shapes CSV."""
    modes = folder / f"{name}_modes.csv"
    rows = ["rotor,mode,frequency_hz,std_hz"]
    m = test.modes
    rows += [f"{m.rotor},{lab},{float(f)!r},{float(s)!r}" for lab, f, s in zip(m.labels, m.frequencies_hz, m.std_hz)]
    modes.write_text("\n".join(rows) + "\n", encoding="utf-8")
    shapes = folder / f"{name}_shapes.csv"
    rows = ["rotor,mode,position_m,amplitude"]
    s = test.shapes
    for lab, xs, amps in zip(s.labels, s.positions_m, s.amplitudes):
        rows += [f"{m.rotor},{lab},{float(x)!r},{float(a)!r}" for x, a in zip(xs, amps)]
    shapes.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return modes, shapes


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("diagnose")
    rotor = load_rotor(R225)
    stations = np.linspace(0.0, rotor.shaft_length_m, 7).round(6)
    # the hidden end mass in the exact reference's own terms (no FE extension): a 5 kg rigid body
    # at x = 0 (a hub with inertia, and one overhanging the end: tests/test_discrepancy.py)
    truth = with_end_body(reference_truth(rotor, "branched"), side="left", mass_kg=5.0)
    hidden = synthesize(rotor, "branched", relative_noise=0.003, seed=1, truth=truth, positions_m=stations)
    clean = synthesize(rotor, "branched", {"Kc": 5e10}, relative_noise=0.003, seed=1, positions_m=stations)
    out = {}
    out["hidden_modes"], out["hidden_shapes"] = _write(hidden, "hidden", folder)
    out["clean_modes"], out["clean_shapes"] = _write(clean, "clean", folder)
    out["folder"] = folder
    return out


def _check_schema(d: dict) -> None:
    for key, kind in REQUIRED.items():
        assert key in d, f"missing key {key!r}"
        assert isinstance(d[key], kind), f"{key}: {type(d[key]).__name__}"
    assert d["rotor_id_version"] == rotor_id.__version__
    assert d["mode_labels"] == [1, 2, 3, 4]
    assert len(d["residuals_sigma"]) == len(d["per_mode_values"]) == 4
    assert d["verdict"] in ("consistent", "discrepancy")


@pytest.mark.slow  # 47 s of a worker under load 9 (the suite 4.7x its quiet time: ~10 s)
def test_hidden_end_mass_is_a_discrepancy_named_with_its_estimate(data):
    code, out, err = run("diagnose", R225, data["hidden_modes"], "--json")
    assert code == 0, err
    d = json.loads(out)
    _check_schema(d)
    assert d["verdict"] == "discrepancy"
    # 225IIP is mirror-symmetric: its frequencies cannot tell which end carries the mass, so the side is
    # undetermined, both sides the alternatives (the truth's is the left); the estimates at one of them
    sides = {"end_mass_left", "end_mass_right"}
    assert d["causes"] == ["end_mass"] and d["sides"] == {"end_mass": "undetermined"}
    assert sides <= set(d["alternatives"])
    named = next(s for s in sorted(sides) if f"{s}_kg" in d["estimates"])
    assert 3.0 < d["estimates"][f"{named}_kg"] < 7.0  # truth 5 kg
    assert d["units"][f"{named}_kg"] == "kg" and d["units"]["Kc"] == "N/m"
    assert d["base_p_value"] < 0.05
    assert d["error_after_pct"] < d["error_before_pct"]
    assert d["heldout_error_after_pct"] < d["heldout_error_before_pct"]
    assert d["inputs"]["modes"]["sha256"] == sha256(data["hidden_modes"])
    assert d["inputs"]["rotor"]["sha256"] == sha256(R225)
    assert d["shapes"] is None and d["uses_shapes"] is False
    assert d["closest"] is None  # a cause was named
    assert d["forms"][named] in ("point_mass", "rigid_body")
    assert d["sigma_basis"] == "budget"
    assert d["options"] == {"model": "branched", "heldout": True, "figures": None, "noise_model": "budget",
                            "repeatability_pct": None, "shape_repeatability_pct": None}
    assert d["error_budget"]["repeatability_pct"] == 0.3 and len(d["error_budget"]["total_hz"]) == 4


def test_clean_data_are_consistent_and_shapes_give_mac_and_comac(data):
    code, out, err = run("diagnose", R225, data["clean_modes"], "--shapes", data["clean_shapes"], "--json")
    assert code == 0, err
    d = json.loads(out)
    _check_schema(d)
    assert d["verdict"] == "consistent"
    assert d["causes"] == [] and d["alternatives"] == [] and d["excluded_modes"] == []
    assert d["inputs"]["shapes"]["sha256"] == sha256(data["clean_shapes"])
    s = d["shapes"]
    assert s["labels"] == [1, 2, 3, 4] and len(s["mac"]) == 4
    assert len(s["stations_m"]) == len(s["comac"]) == 7
    for v in s["mac"] + s["comac"]:
        assert 0.0 <= v <= 1.0
    assert min(s["mac"]) > 0.95  # the model is right: its shapes match
    # the shapes entered every fit, their sigma estimated at the frequency-only base fit
    assert d["uses_shapes"] is True and d["shape_sigma_basis"] == "estimated_at_frequency_fit"
    assert d["base"]["dof"] > 3  # both parts counted


def test_shape_measures_follow_their_formulas(data):
    rotor = load_rotor(R225)
    model = build_model(rotor, "branched")
    shapes = load_shapes(data["hidden_shapes"], rotors=rotor, rotor=rotor.name)[rotor.name]
    c = compare_shapes(model, [5e10], shapes, [1, 2, 3, 4])
    m, a = np.array(c.measured), np.array(c.model_at_stations)  # (modes, stations): one set of stations
    raw = np.array(shapes.amplitudes)
    mac = (raw * a).sum(1) ** 2 / ((raw**2).sum(1) * (a**2).sum(1))
    comac = np.abs(m * a).sum(0) ** 2 / ((m**2).sum(0) * (a**2).sum(0))
    np.testing.assert_allclose(c.mac, mac, rtol=1e-12)
    np.testing.assert_allclose(c.comac, comac, rtol=1e-12)
    # each measured shape is scaled onto the model's in the least-squares sense
    np.testing.assert_allclose(((m - a) * m).sum(1), 0.0, atol=1e-12)


@pytest.mark.slow  # 22 s of a worker under load 9 (the suite 4.7x its quiet time: ~5 s)
def test_human_report_and_figures(data):
    out_dir = data["folder"] / "figs"
    before = {p: sha256(data[p]) for p in ("hidden_modes", "hidden_shapes")}
    code, out, err = run("diagnose", R225, data["hidden_modes"], "--shapes", data["hidden_shapes"],
                         "--no-heldout", "--figures", out_dir)
    assert code == 0, err
    for text in ("verdict: DISCREPANCY", "noise test: chi2", "end_mass_", "_kg", "kg", "N/m",
                 "[[Per-mode values]]", "spread:", "[[Alternatives]]", "[[Excluded modes]]",
                 "held out: not computed (--no-heldout)", "MAC", "COMAC per station", "x = 0.0000 m"):
        assert text in out, text
    assert sorted(p.name for p in out_dir.iterdir()) == sorted(FIGURES)  # and no temporary left behind
    for name in FIGURES:
        assert (out_dir / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert {p: sha256(data[p]) for p in before} == before
    assert not any(p.name.startswith(".") for p in data["folder"].iterdir())


def test_missing_file_is_exit_3_with_one_line(data):
    code, out, err = run("diagnose", R225, data["folder"] / "nope.csv", "--json")
    assert code == 3
    assert out == ""
    assert len(err.strip().splitlines()) == 1 and err.startswith("rotor-id: error:")


def test_figures_onto_a_file_is_refused_before_any_work(data):
    code, out, err = run("diagnose", R225, data["clean_modes"], "--figures", data["clean_modes"])
    assert code == 3 and out == ""
    assert "--figures must name a folder" in err and len(err.strip().splitlines()) == 1
