"""``rotor-id fit``: one rotor's core parameter from its measured frequencies (parse and format only)."""

from __future__ import annotations

import argparse

from ._noise import add_noise_arguments, noise_options, shape_noise_option
from ._common import (
    ELEMENT_LENGTH_HELP,
    EXIT_OK,
    FIT_MODEL_CHOICES,
    dumps,
    positive_float,
    positive_int,
    read_one_rotor,
    warn,
    with_provenance,
)

HELP = "fit a core model's parameter to one rotor's measured frequencies"
#: As ``rotor_id.fit.single.SOLVERS`` (tests/test_cli.py checks they agree).
SOLVER_CHOICES = ("scipy", "ipopt")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("rotor", metavar="ROTOR.toml", help="rotor geometry file")
    p.add_argument("modes", metavar="MODES.csv", help="measured natural frequencies (the rotor's rows are used)")
    p.add_argument("--model", required=True, choices=FIT_MODEL_CHOICES, help="core model whose parameter is fitted")
    p.add_argument("--shapes", metavar="SHAPES.csv", help="measured mode shapes: fitted with the frequencies (sigma from amplitude_std, else estimated), modes paired by MAC")
    p.add_argument("--solver", choices=SOLVER_CHOICES, default="scipy", help="least_squares (default) or IPOPT via CasADi")
    p.add_argument("--element-length", type=positive_float, metavar="M", help=ELEMENT_LENGTH_HELP)
    p.add_argument("--vary", metavar="NAMES", help="comma-separated parameters to fit (default: the model's own): "
                   "the model's (Kc), a mechanism's (shaft_modulus, all its parameters) or one of them "
                   "(shaft_modulus_factor); the others stay at their defaults. A warning names the pairs "
                   "the data cannot separate")
    p.add_argument("--ceiling-draws", type=positive_int, default=None, metavar="N",
                   help="draws over the rotor file's [uncertainty] table for the probability that each measured "
                        "frequency lies above the physical ceiling (default 10, each a model build and a solve: Monte Carlo "
                        "standard error <= 0.16, printed beside it); without the table there is no probability, the report says so")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the report")
    add_noise_arguments(p, shapes=True)


def status_lines(result) -> list[str]:
    """Everything about a result's status a reader must not miss (its JSON holds it too)."""
    from ..report.fit import separation_sentences

    out = [] if result.converged else [f"the fit did not converge: {result.status}"]
    out.extend(result.warnings)  # bounds, competing minima, pairing, no degrees of freedom
    out.extend(separation_sentences(result))  # --vary: parameters the data cannot separate
    return list(dict.fromkeys(out))


def run(args: argparse.Namespace) -> int:
    from ..fit import fit_rotor
    from ..fit.parameters import parameters_for
    from ..fit.vary import resolve_vary
    from ..models import build_model
    from ..fit.noise import standard_uncertainty_hz
    from ..modal.ceiling import beyond_ceiling, core_limits
    from ..modal.ceiling_prior import N_FILE_CEILING_DRAWS, file_ceiling_probability
    from ..report.fit import ceiling_sentence, format_ceiling

    case = read_one_rotor(args.rotor, args.modes, args.shapes)
    extensions, varied = resolve_vary(case.rotor, args.model, args.vary.split(",")) if args.vary is not None else ((), None)
    model = build_model(case.rotor, args.model, element_length_m=args.element_length, extensions=extensions)
    noise_model, repeatability_pct = noise_options(args)
    params = parameters_for(model, vary=varied)
    result = fit_rotor(model, case.measured, case.shapes, params=params, solver=args.solver, noise_model=noise_model,
                       repeatability_pct=repeatability_pct, shape_repeatability_pct=shape_noise_option(args))
    limits = core_limits(case.rotor, n_modes=max(result.pairing.model_modes) + 1, element_length_m=args.element_length)
    above = beyond_ceiling(limits, result.measured_hz, result.pairing.model_modes)
    draws = args.ceiling_draws or N_FILE_CEILING_DRAWS
    std = dict(zip(case.measured.labels, standard_uncertainty_hz(case.measured.frequencies_hz, case.measured.std_hz)))
    prob = file_ceiling_probability(case.rotor, result.measured_hz, [std[lab] for lab in result.mode_labels],
                                    model_modes=result.pairing.model_modes, element_length_m=args.element_length,
                                    n_draws=draws, nominal_ceiling_hz=limits.ceiling_hz)  # fmt: skip
    if args.json:
        ceiling = {"ceiling_hz": limits.ceiling_hz, "floor_hz": limits.floor_hz,
                   "beyond_ceiling": [int(result.mode_labels[i]) for i in above],
                   "ceiling": {**prob.to_dict(), "labels": [int(lab) for lab in result.mode_labels]}}
        print(dumps(with_provenance({**result.to_dict(), **ceiling}, case.inputs,
                                    {"element_length_m": args.element_length, "noise_model": noise_model,
                                     "repeatability_pct": result.error_budget.repeatability_pct
                                     if result.error_budget is not None else None,
                                     "shape_repeatability_pct": result.shape_error_budget.repeatability_pct
                                     if result.shape_error_budget is not None else None,
                                     "ceiling_draws": draws})))
    else:
        print(result.fit_report())
        print(format_ceiling(limits, result, above, prob))
        for message in status_lines(result):
            warn(message)
        if above:
            warn(ceiling_sentence(result, above))
    return EXIT_OK
