"""False-alarm rate of the diagnosis with measured shapes on clean reference-truth data.

Clean data as tests/test_discrepancy_shapes.py (225IIP, exact reference, branched Kc = 3e10,
frequency noise 0.3 %, shape noise 2 % of the largest amplitude at 9 stations). Prints, per
sigma basis, the alarms over the seeds and the mean shape and frequency chi-square of the base
fit against their dof. Usage: ``python benchmarks/bench_shapes_false_alarm.py [first_seed n_seeds]``.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time

import numpy as np

from rotor_id.discrepancy.diagnose import diagnose
from rotor_id.fit import fit_rotor
from rotor_id.io import load_rotor
from rotor_id.models import build_model
from rotor_id.paper.tables import rotors_dir
from rotor_id.synthetic import synthesize


def main(first: int = 100, n: int = 40) -> None:
    rot = load_rotor(rotors_dir() / "225IIP.toml")
    x = [s * rot.shaft_length_m for s in np.linspace(0.02, 0.98, 9)]
    model = build_model(rot, "branched")
    for given in (False, True):
        alarms, chi2_s, chi2_f, t0 = [], [], [], time.time()
        for seed in range(first, first + n):
            data = synthesize(rot, "branched", {"Kc": 3e10}, n_modes=4, relative_noise=0.003, seed=seed,
                              positions_m=x, shape_noise=0.02)
            shapes = data.shapes
            if given:
                shapes = dataclasses.replace(shapes, amplitude_std=tuple(np.full(a.size, 0.02) for a in shapes.amplitudes))
            d = diagnose(rot, data.modes, shapes=shapes, heldout=False)
            if d.verdict != "consistent":
                alarms.append(seed)
            if given:  # the default-mesh fit's parts, for the record
                r = fit_rotor(model, data.modes, shapes, per_mode=False)
                chi2_s.append(r.chi2_shapes)
                chi2_f.append(r.chi2_frequencies)
        label = "amplitude_std given" if given else "sigma estimated at the base fit"
        print(f"{label}: {len(alarms)}/{n} alarms = {len(alarms) / n:.1%} (seeds {first}-{first + n - 1}: {alarms}); "
              f"{time.time() - t0:.0f} s, load {os.getloadavg()[0]:.1f}")
        if chi2_s:
            print(f"  default-mesh fit: mean chi2_shapes {np.mean(chi2_s):.2f} (dof 32), "
                  f"mean chi2_frequencies {np.mean(chi2_f):.2f}")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
