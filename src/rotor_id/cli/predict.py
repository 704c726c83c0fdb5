"""``rotor-id predict``: an untested rotor's frequencies from a hierarchical calibration (parse and format only)."""

from __future__ import annotations

import argparse
import json

from ..errors import InputError
from ._common import EXIT_OK, FIT_MODEL_CHOICES, dumps, positive_int, read_input, rotor_from, with_provenance

HELP = "predicted frequencies of an untested rotor, with 50 % and 95 % predictive bands, from rotor-id calibrate --hierarchical"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("rotor", metavar="ROTOR.toml", help="the rotor to predict (its [uncertainty] table as geometry nuisances)")
    p.add_argument("--calibration", required=True, metavar="CAL.json", help="output of rotor-id calibrate --hierarchical --out")
    p.add_argument("--model", choices=FIT_MODEL_CHOICES, help="check that the calibration is of this core model")
    p.add_argument("--n-modes", type=positive_int, metavar="N", help="modes to predict (default: as calibrated)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")


def run(args: argparse.Namespace) -> int:
    from ..fleet.calibration_json import read_calibration
    from ..fleet.geometry import geometry_for
    from ..fleet.predict import predict_rotor
    from ..report.fleet import format_prediction_text

    cal_in = read_input(args.calibration)
    try:
        obj = json.loads(cal_in.text())
    except json.JSONDecodeError as err:
        raise InputError(f"not JSON: {err.msg} (line {err.lineno})", file=cal_in.path) from None
    stored = read_calibration(obj, cal_in.path)
    if args.model is not None and args.model != stored.model:
        raise InputError(f"the calibration is of model {stored.model!r}, not {args.model!r}", file=cal_in.path, field="model")
    rotor_in = read_input(args.rotor)
    rotor = rotor_from(rotor_in)
    geometry = geometry_for(rotor, "paper" if stored.geometry_source == "paper" else "file")
    pred = predict_rotor(geometry, stored, n_modes=args.n_modes)
    if args.json:
        result = {
            "rotor": pred.rotor,
            "frequencies_hz": pred.median_hz.tolist(),
            "band50_hz": pred.to_dict()["band50_hz"],
            "band95_hz": pred.to_dict()["band95_hz"],
            "model": stored.model,
            "calibration": {"path": cal_in.path, "sha256": cal_in.sha256, "method": stored.method, "parameter": stored.parameter},
        }
        print(dumps(with_provenance(result, {"rotor": rotor_in.provenance(), "calibration": cal_in.provenance()}, {"n_modes": args.n_modes})))
    else:
        print(format_prediction_text(pred, stored.model))
    return EXIT_OK
