"""Lack of fit said aloud: raised on misspecified data, not on clean data at the stated noise.

Every truth is the exact reference solver (``rotor_id.synthetic``, ``rotor_id.reference.mechanisms``:
no FE code); the fitted model is the FE branched model of the same rotor.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json

import numpy as np
import pytest
import scipy.stats

from rotor_id.budget import budget_models
from rotor_id.cli import main
from rotor_id.errors import InputError
from rotor_id.fit import fit_rotor
from rotor_id.fit.lack_of_fit import NOISE_TEST_LEVEL, noise_test
from rotor_id.io import load_rotor
from rotor_id.models import build_model
from rotor_id.paper.tables import rotors_dir
from rotor_id.reference import from_rotor
from rotor_id.reference.mechanisms import with_end_body
from rotor_id.synthetic import synthesize

KC = 7.0e10
R225 = rotors_dir() / "225IIP.toml"


@pytest.fixture(scope="module")
def rotor():
    return load_rotor(R225)


@pytest.fixture(scope="module")
def model(rotor):
    return build_model(rotor, "branched")


@pytest.fixture(scope="module")
def shared(model):
    """The budget's models of ``model`` (refined mesh, swaps), built once for the seeds of a study."""
    return budget_models(model)


def test_a_fit_given_the_budgets_models_equals_one_that_builds_its_own(rotor, model, shared):
    data = _clean(rotor, 7, 0.005, 0.0005)
    own, given = fit_rotor(model, data), fit_rotor(model, data, budget_models=shared)
    assert given.values.tolist() == own.values.tolist() and given.ci95.tolist() == own.ci95.tolist()
    assert given.chi2 == own.chi2 and given.flags == own.flags
    assert given.error_budget.total_hz.tolist() == own.error_budget.total_hz.tolist()
    with pytest.raises(InputError, match="budget_models") as info:
        fit_rotor(build_model(rotor, "branched"), data, budget_models=shared)  # another model's
    assert info.value.field == "budget_models"
    with pytest.raises(InputError, match="noise_model='measured' uses none"):
        fit_rotor(model, data, noise_model="measured", budget_models=shared)


def _clean(rotor, seed: int, scatter: float, stated: float):
    modes = synthesize(rotor, "branched", {"Kc": KC}, relative_noise=scatter, seed=seed).modes
    return dataclasses.replace(modes, std_hz=modes.std_hz * (stated / scatter))


def test_hidden_end_mass_is_lack_of_fit(rotor, model):
    """A 3 kg coupling half at the right shaft end (4 % of the rotor's mass), 0.1 % stated noise."""
    truth = with_end_body(from_rotor(rotor, "branched", KC), side="right", mass_kg=3.0)
    data = synthesize(rotor, "branched", relative_noise=0.001, seed=3, truth=truth).modes
    result = fit_rotor(model, data)
    assert "lack_of_fit" in result.flags and result.noise_test.failed
    assert result.noise_test.quote == "birge"
    assert any(w.startswith("lack of fit: chi-square") for w in result.warnings)
    # the Birge interval is the formal one widened by sqrt(reduced chi-square), Student-t quantile
    formal_half = np.log10(result.ci95[0, 1] / result.ci95[0, 0]) / 2
    birge_half = np.log10(result.noise_test.ci95_birge[0, 1] / result.noise_test.ci95_birge[0, 0]) / 2
    ratio = scipy.stats.t.ppf(0.975, result.dof) / scipy.stats.norm.ppf(0.975) * np.sqrt(result.chi2 / result.dof)
    assert birge_half == pytest.approx(formal_half * ratio, rel=1e-6)


def test_scatter_larger_than_stated_is_lack_of_fit(rotor, model, shared):
    """3 % test-to-test scatter, 0.1 % stated: flagged on at least 9 of 10 seeds (as run: 10)."""
    flagged = sum("lack_of_fit" in fit_rotor(model, _clean(rotor, s, 0.03, 0.001), per_mode=False,
                                             budget_models=shared).flags
                  for s in range(10))
    assert flagged >= 9


@pytest.mark.slow
def test_clean_data_at_the_stated_noise_is_rarely_flagged(rotor, model, shared):
    """50 seeds of clean data, 0.5 % scatter stated exactly, repeatability 0: the false-flag rate.

    At a nominal 1 % rate, P(4 or more of 50) = 0.0016: the test can tell a rate well above 1 %
    (e.g. 10 %: P(<= 3 of 50) = 0.25), not one between 0 and 2 %. The model-form part (a shear swap
    the truth does not make) makes the test conservative. As run: 0 of 50.
    """
    flags = [fit_rotor(model, _clean(rotor, 1000 + s, 0.005, 0.005), per_mode=False, repeatability_pct=0.0,
                       budget_models=shared).flags
             for s in range(50)]
    assert sum("lack_of_fit" in f for f in flags) <= 3


def test_interval_excluding_every_per_mode_value_is_flagged(rotor, model):
    """The measured noise model on the reconstruction's Table 3 data keeps today's status; under the
    budget its interval is flagged whenever it excludes every per-mode value."""
    from rotor_id.io import load_modes

    modes = load_modes(rotors_dir().parent / "modes_table3.csv")["225IIP"]
    unbranched = build_model(rotor, "unbranched")
    result = fit_rotor(unbranched, modes)
    test = noise_test(result)
    spread = [v for vals in result.per_mode_values for v in vals]
    lo, hi = result.ci95[0]
    assert test.excludes_per_mode == all(v < lo or v > hi for v in spread)
    if test.excludes_per_mode:
        assert "lack_of_fit" in result.flags
    assert "lack_of_fit" not in fit_rotor(unbranched, modes, noise_model="measured").flags


def _run(*argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def test_cli_says_lack_of_fit_on_stderr_and_in_json(rotor, tmp_path):
    truth = with_end_body(from_rotor(rotor, "branched", KC), side="right", mass_kg=3.0)
    modes = synthesize(rotor, "branched", relative_noise=0.001, seed=3, truth=truth).modes
    csv = tmp_path / "m.csv"
    csv.write_text("rotor,mode,frequency_hz,std_hz\n" + "".join(
        f"{rotor.name},{k},{float(f)!r},{float(s)!r}\n" for k, f, s in zip(modes.labels, modes.frequencies_hz, modes.std_hz)))
    code, out, err = _run("fit", R225, csv, "--model", "branched")
    assert code == 0
    assert any(line.startswith("rotor-id: warning: lack of fit") for line in err.splitlines()), err
    assert "[[Error budget]]" in out and "Birge-scaled 95%" in out and "quote the Birge-scaled interval" in out
    for part in ("measurement", "repeatability", "discretisation", "model_form", "geometry", "total"):
        assert part in out
    code, out, _ = _run("fit", R225, csv, "--model", "branched", "--json", "--repeatability-pct", "0.1")
    data = json.loads(out)
    assert "lack_of_fit" in data["flags"] and data["noise_test"]["failed"] and data["noise_test"]["quote"] == "birge"
    assert data["error_budget"]["repeatability_pct"] == 0.1
    assert data["std_hz"] == pytest.approx(data["error_budget"]["total_hz"])
    code, out, _ = _run("fit", R225, csv, "--model", "branched", "--json", "--noise-model", "measured")
    data = json.loads(out)
    assert data["error_budget"] is None and data["noise_model"] == "measured" and "lack_of_fit" not in data["flags"]
    assert data["std_hz"] == pytest.approx(list(modes.std_hz))


def test_noise_model_choices_agree():
    from rotor_id.cli._noise import NOISE_MODEL_CHOICES
    from rotor_id.fit.budgeted import NOISE_MODELS

    assert NOISE_MODEL_CHOICES == NOISE_MODELS
    assert NOISE_TEST_LEVEL == 0.01


@pytest.mark.slow
def test_coverage_under_an_unstated_scatter(rotor, model, shared):
    """0.5 % test-to-test scatter, std_hz stated 10x smaller, 50 seeds: the fraction whose quoted 95 %
    interval (Birge-scaled where lack_of_fit, else formal) covers the truth.

    As run (benchmarks/bench_budget.py, 60 seeds): budget 0.78 with the default 0.3 % repeatability
    (below the real 0.5 %: the budget cannot know an unstated scatter, and the 3-dof noise test
    flags only 5 of 60), 0.90 with --repeatability-pct 0.5; measured-only 0.08. Bounds at the
    binomial 95 % range's lower end (0.65, 0.80) and upper end for measured (0.20).
    """
    def quoted(result):
        return result.noise_test.ci95_birge[0] if result.noise_test.quote == "birge" else result.ci95[0]

    hits = {"budget": 0, "stated": 0, "measured": 0}
    for seed in range(50):
        data = _clean(rotor, seed, 0.005, 0.0005)
        for key, result, ci in (
            ("budget", r := fit_rotor(model, data, per_mode=False, budget_models=shared), quoted(r)),
            ("stated", s := fit_rotor(model, data, per_mode=False, repeatability_pct=0.5, budget_models=shared), quoted(s)),
            ("measured", m := fit_rotor(model, data, per_mode=False, noise_model="measured"), m.ci95[0]),
        ):
            hits[key] += bool(ci[0] <= KC <= ci[1])
    print(f"\ncoverage over 50 seeds: {hits}")
    assert hits["budget"] >= 0.65 * 50 and hits["stated"] >= 0.80 * 50 and hits["measured"] <= 0.20 * 50
