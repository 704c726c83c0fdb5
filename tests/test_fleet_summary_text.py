"""The fleet summary's ceiling table and its what-the-rotors-tell paragraph follow the numbers they are given."""

from __future__ import annotations

import numpy as np

from rotor_id.fleet.ceiling_prior import CeilingProbability
from rotor_id.fleet.paper_study import FleetModelRow, FleetPaperStudy, ceiling_markdown, what_the_rotors_tell


def _ceiling(name, f, c, p):
    f, c, p = (np.array(x, float) for x in (f, c, p))
    return CeilingProbability(rotor=name, source="paper", measured_hz=f, sigma_hz=0.01 * f, model_modes=tuple(range(f.size)),
                              nominal_ceiling_hz=c, ceiling_q_hz=np.array([c * 0.9, c, c * 1.1]), p_above=p,
                              p_above_se=0.01 + 0 * p, p_above_geometry_only=p, n_draws=100, n_invalid=0)


def test_ceiling_table_counts():
    text = ceiling_markdown([_ceiling("A", [700, 1200], [713, 1183], [0.23, 0.62]), _ceiling("B", [500], [450], [0.9])])
    assert "| A | 700 / 713 / 0.23 +- 0.01 | 1200 / 1183 / 0.62 +- 0.01 | 100/100 |" in text
    assert "| B | 500 / 450 / 0.90 +- 0.01 | - | 100/100 |" in text
    assert "mode 1 1, mode 2 1; with P(above) > 0.5: mode 1 1, mode 2 1 (of 2)" in text


def _methods(is95: dict[str, float]) -> dict:
    return {k: {"mean_abs_error_pct": 9.0, "interval_score_95_pct": v, "mean_band95_width_pct": 50.0} for k, v in is95.items()}


def _row(paired_bare: tuple[float, float], paired_fixed: tuple[float, float]) -> FleetModelRow:
    interval = lambda lo, hi: {"interval_score_95_pct": {"mean": 0.5 * (lo + hi), "bootstrap_95": [lo, hi]}}  # noqa: E731
    baselines = {
        "methods": _methods({"bare_shaft_mode_bias": 60.0, "fixed_value_mode_bias": 50.0, "lsq_shared_value": 80.0, "hierarchical": 70.0}),
        "design_after_data": ["mode-wise bias ...", "on from 5 rotors ..."],
        "paired_vs_hierarchical": {"bare_shaft_mode_bias": interval(*paired_bare), "fixed_value_mode_bias": interval(*paired_fixed),
                                   "lsq_shared_value": interval(1.0, 20.0)},
    }  # fmt: skip
    return FleetModelRow("branched", None, 9.0, 0.94, 22.0, 4.8, 0.07, 1.0, {}, {}, baselines)


def test_paragraph_follows_the_intervals():
    text = what_the_rotors_tell(FleetPaperStudy((_row((-30.0, 0.5), (-23.0, -7.0)),), ("A",), "laplace"))
    assert "fixed value mode bias" in text and "better than the hierarchical" in text
    assert "no core model beats it beyond the bootstrap spread" in text and "designed after seeing these rotors" in text
    text = what_the_rotors_tell(FleetPaperStudy((_row((5.0, 40.0), (-3.0, 4.0)),), ("A",), "laplace"))
    assert "not distinguishable from the hierarchical" in text and "beats it beyond the bootstrap spread with the branched" in text
