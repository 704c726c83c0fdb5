"""``rotor-id fit``'s ceiling probability over the rotor file's ``[uncertainty]`` table, as the user runs it.

Closed form (as tests/test_ceiling_prior_file.py): the ceiling is the core bonded at the shaft steel's
modulus, so with the modulus the file's only tolerance, ``E ~ N(E0, sd^2)``, each ceiling frequency is
``c0 sqrt(E / E0)`` and ``P(f above) = E_x[Phi((f - c0 sqrt(1 + (sd / E0) x)) / s)]``, ``x ~ N(0, 1)``,
``s`` the measurement's 1 % default: a one-dimensional integral by quadrature, no solver in it; ``c0`` is the
nominal ceiling the same JSON reports (checked against every core model in tests/test_core_limits.py).
"""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate
from scipy.stats import norm

from rotor_id.cli import main
from rotor_id.modal.ceiling_prior import N_FILE_CEILING_DRAWS

ROOT = Path(__file__).resolve().parents[1]
R225 = ROOT / "measurements" / "rotors" / "225IIP.toml"
MODES = ROOT / "measurements" / "modes_table3.csv"
SD_REL = 0.2  # 20 % on the modulus: P(above) near 0.88 on modes 1-2 and 0.07 on mode 3, so the test can fail

pytestmark = pytest.mark.slow  # two fits and 40 rebuilds: ~10-30 s


def run(*argv: object) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def test_fit_json_ceiling_over_the_file_table_matches_the_closed_form(tmp_path):
    e0 = 205e9
    rotor = tmp_path / "225IIP.toml"
    rotor.write_text(R225.read_text() + f'\n[uncertainty]\n"shaft.material.youngs_modulus_pa" = {SD_REL * e0!r}\n')
    code, out, err = run("fit", rotor, MODES, "--model", "branched", "--json")
    assert code == 0, err
    data = json.loads(out)
    c = data["ceiling"]
    assert c["source"] == "uncertainty" and c["n_draws"] == N_FILE_CEILING_DRAWS and c["n_valid"] == c["n_draws"] - c["n_invalid"]
    assert c["labels"] == [1, 2, 3, 4] and c["model_modes"] == [1, 2, 3, 4] and data["options"]["ceiling_draws"] == c["n_draws"]
    f, c0 = np.array(c["measured_hz"]), np.array(c["nominal_ceiling_hz"])
    assert c0 == pytest.approx(np.array(data["ceiling_hz"])[:4], rel=1e-12)
    exact = [integrate.quad(lambda x: norm.pdf(x) * norm.cdf((fj - cj * np.sqrt(max(1.0 + SD_REL * x, 0.0))) / (0.01 * fj)), -8, 8)[0]
             for fj, cj in zip(f, c0)]  # fmt: skip
    p, se = np.array(c["p_above"]), np.array(c["p_above_se"])
    assert 0.6 < exact[0] < 0.95 and 0.02 < exact[2] < 0.2  # the case discriminates
    # the Monte Carlo estimate within 4 of its own reported standard errors (+0.01 where se is near 0)
    assert np.all(np.abs(p - exact) < 4 * se + 0.01), (p, exact, se)
    code, text, _ = run("fit", rotor, MODES, "--model", "branched")
    assert code == 0 and "P(above)  MC se" in text and f"{c['n_valid']} valid of {c['n_draws']} draws" in text


def test_fit_without_a_table_says_there_is_no_prior():
    code, out, _ = run("fit", R225, MODES, "--model", "unbranched", "--json")
    c = json.loads(out)["ceiling"]
    assert code == 0 and c["source"] == "none" and c["p_above"] == [None] * 4 and c["n_draws"] == 0
    assert "no [uncertainty] table" in c["note"] and c["nominal_above"] == [True, True, False, False]
    code, text, _ = run("fit", R225, MODES, "--model", "unbranched")
    assert code == 0 and "P(above): none (the rotor file has no [uncertainty] table" in text


def test_ceiling_draws_must_be_positive():
    code, out, err = run("fit", R225, MODES, "--model", "unbranched", "--ceiling-draws", "0")
    assert code == 2 and out == "" and "--ceiling-draws" in err
