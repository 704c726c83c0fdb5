"""A gap in the measured mode labels (formats.md section 2): pairing by order skips that model mode.

Data: the exact mesh-free reference solver (:func:`rotor_id.synthetic.synthesize`, no FE code) of
225IIP's branched model at Kc = 3e10 N/m, its four lowest modes with 0.5 % noise; the test
then "does not measure" mode 2 (a ``-`` row, or label 3 right after label 1). Before the fix the
labels 1, 3, 4 paired with model modes 1, 2, 3: Kc went to its upper bound and the report blamed
the rotor file. The truth's Kc is used only to judge the fit. The fits are on the stated noise
(``noise_model="measured"``): the pairing is the subject, not the error budget.
"""

from __future__ import annotations

import json
import functools
from pathlib import Path

import numpy as np
import pytest

from rotor_id.cli import main
from rotor_id.fit import fit_rotor
from rotor_id.modal.shapes.pairing import order_places, pair_by_order
from rotor_id.io import load_rotor
from rotor_id.io.modes_csv import loads_modes
from rotor_id.measured import MeasuredModes, MeasuredShapes
from rotor_id.models import build_model
from rotor_id.synthetic import synthesize

ROTOR_PATH = Path(__file__).resolve().parent.parent / "measurements" / "rotors" / "225IIP.toml"
TRUTH_KC = 3e10
#: The default-mesh FE model's bias in Kc against the exact truth, noise-free, on 225IIP: -2.54 %
#: (tests/test_fit_single.py); with 0.5 % noise on three modes, 3 standard errors more are allowed.
KC_REL_TOL = 0.05


@functools.lru_cache(maxsize=None)
def _data():
    rotor = load_rotor(ROTOR_PATH)
    stations = np.linspace(0.02, 0.98, 9) * rotor.shaft_length_m
    return rotor, synthesize(rotor, "branched", {"Kc": TRUTH_KC}, seed=0, positions_m=stations)


def _csv(frequencies_hz, std_hz, gap: str) -> str:
    """Modes 1, 3, 4 of the test; ``gap``: ``"dash"`` writes mode 2 as ``-``, ``"skip"`` leaves its row out."""
    rows = ["rotor,mode,frequency_hz,std_hz"]
    for label, (f, s) in enumerate(zip(frequencies_hz, std_hz), start=1):
        if label == 2:
            if gap == "dash":
                rows.append("225IIP,2,-,")
            continue
        rows.append(f"225IIP,{label},{float(f)!r},{float(s)!r}")
    return "\n".join(rows) + "\n"


def test_order_places_count_the_labels():
    assert order_places((1, 2, 3, 4)) == (0, 1, 2, 3)
    assert order_places((1, 3, 4)) == (0, 2, 3)
    assert pair_by_order((1, 2)).notes == ()
    assert "skips model mode(s) 2, 3" in pair_by_order((1, 4)).notes[0]


@pytest.mark.parametrize("gap", ["dash", "skip"])
def test_a_gap_skips_the_model_mode(gap):
    rotor, data = _data()
    measured = loads_modes(_csv(data.modes.frequencies_hz, data.modes.std_hz, gap), rotor="225IIP", source="m.csv")["225IIP"]
    assert measured.labels == (1, 3, 4)
    result = fit_rotor(build_model(rotor, "branched"), measured, per_mode=False, noise_model="measured")
    print(f"\ngap ({gap}): Kc {result.value:.4g} N/m (truth {TRUTH_KC:.3g}), reduced chi2 {result.reduced_chi2:.3g}")
    assert result.pairing.model_modes == (0, 2, 3)
    assert abs(result.value / TRUTH_KC - 1) < KC_REL_TOL
    assert "at_bound" not in result.flags
    assert any("skips model mode(s) 2" in n for n in result.notes)
    assert any("row 3: mode 2" in n for n in result.notes) == (gap == "dash")  # the skipped row's promised note
    assert result.to_dict()["notes"] == list(result.notes)
    assert "[[Notes]]" in result.fit_report() and "skips model mode(s) 2" in result.fit_report()


def _subset(modes: MeasuredModes, rows: list[int], labels: tuple[int, ...]) -> MeasuredModes:
    return MeasuredModes(modes.rotor, labels, modes.frequencies_hz[rows], modes.std_hz[rows], source=modes.source)


def test_mac_pairing_decides_for_itself_and_says_where_it_differs():
    """Shapes of modes 1, 3, 4 pair with model modes 1, 3, 4 without a note; labels 2 and 3 written the other way
    round (frequencies and shapes swapped together) pair by MAC with a note naming both pairings."""
    rotor, data = _data()
    model = build_model(rotor, "branched")
    keep = [0, 2, 3]
    modes = _subset(data.modes, keep, (1, 3, 4))
    shapes = MeasuredShapes("225IIP", (1, 3, 4), tuple(data.shapes.positions_m[i] for i in keep),
                            tuple(data.shapes.amplitudes[i] for i in keep))
    gap = fit_rotor(model, modes, shapes, per_mode=False, noise_model="measured")
    assert gap.pairing.method == "mac" and gap.pairing.model_modes == (0, 2, 3)
    assert not [n for n in gap.notes if "the MAC pairs" in n]
    report = gap.fit_report()  # the cross-MAC matrix in the text report, the pairs marked
    rows = report[report.index("[[MAC]]"):].splitlines()[2:5]
    assert [r.split()[0] for r in rows] == ["1", "3", "4"]
    assert [next(j for j, cell in enumerate(r.split()[1:]) if cell.endswith("*")) for r in rows] == [0, 2, 3]
    perm = [0, 2, 1, 3]
    swapped = fit_rotor(model, _subset(data.modes, perm, (1, 2, 3, 4)),
                        MeasuredShapes("225IIP", (1, 2, 3, 4), tuple(data.shapes.positions_m[i] for i in perm),
                                       tuple(data.shapes.amplitudes[i] for i in perm)), per_mode=False,
                        noise_model="measured")
    assert swapped.pairing.model_modes == (0, 2, 1, 3)
    assert "measured mode 2: the MAC pairs it with model mode 3, by order it would be model mode 2" in swapped.notes


def test_cli_fit_and_diagnose_show_the_skipped_row(tmp_path, capsys):
    rotor, data = _data()
    path = tmp_path / "modes.csv"
    path.write_text(_csv(data.modes.frequencies_hz, data.modes.std_hz, "dash"))
    assert main(["fit", str(ROTOR_PATH), str(path), "--model", "branched"]) == 0
    out, err = capsys.readouterr()
    assert "row 3: mode 2 of rotor '225IIP' not measured" in out
    assert "geometry or mass problem" not in out + err
    table = out[out.index("[[Modes]]"):].splitlines()[2:5]
    assert [line.split()[:2] for line in table] == [["1", "1"], ["3", "3"], ["4", "4"]]
    assert main(["diagnose", str(ROTOR_PATH), str(path), "--no-heldout", "--json"]) == 0
    out, _ = capsys.readouterr()
    assert any("row 3: mode 2" in n for n in json.loads(out)["notes"])
