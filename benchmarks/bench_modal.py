"""Time of ``rotor-id modal`` on a 13-station, 4-mode impact test, and its recovery figures.

Truth: the exact free-free Euler-Bernoulli beam (closed form, 1 m, first
mode 250 Hz, 10 kg, rigid-body modes included), 13 stations over 0 to
0.96 m (the end x = 0 the largest amplitude of every mode), hammer at x = 0,
damping ratios 1.0, 0.8, 1.2, 0.6 %, accelerance on a 2 Hz grid to 2.6 kHz
(1300 lines), UFF 58b. Noise: complex Gaussian, ``--noise`` (default 0.5 %)
of each FRF's RMS magnitude.

Printed: the wall time of ``rotor-id modal`` (in-process ``main``, imports
warm after the first run; and a cold subprocess run including interpreter
start and imports), with os.getloadavg(); the frequency error, MAC and
damping error per mode; std_hz and amplitude_std against their scatter over
``--seeds`` noise draws.

    PYTHONPATH=src OMP_NUM_THREADS=1 python benchmarks/bench_modal.py [--seeds 20] [--noise 0.005]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from rotor_id.cli import main
from rotor_id.io.uff import read_uff
from rotor_id.modal.ema import identify_modes
from rotor_id.synthetic_frf import free_free_beam_shapes, grid_datasets, modal_superposition_accelerance, uff_bytes

MASS_KG, LENGTH_M, F1_HZ = 10.0, 1.0, 250.0
ZETA = np.array([0.010, 0.008, 0.012, 0.006])


def truth():
    x = np.linspace(0.0, 0.96 * LENGTH_M, 13)
    phi, beta_l = free_free_beam_shapes(x, length_m=LENGTH_M, n_modes=4)
    return x, F1_HZ * (beta_l / beta_l[0]) ** 2, 2.0 * phi / np.sqrt(MASS_KG)


def write(path: Path, noise: float, seed: int) -> None:
    x, f, phi = truth()
    freq = np.arange(0.0, 2600.0, 2.0)
    rig = np.column_stack([np.full(13, 1 / np.sqrt(MASS_KG)), (x - LENGTH_M / 2) / np.sqrt(MASS_KG * LENGTH_M**2 / 12)])
    H = modal_superposition_accelerance(freq, natural_hz=f, damping_ratios=ZETA, response_shapes=phi,
                                        reference_shapes=phi[:1], rigid_response=rig, rigid_reference=rig[:1],
                                        noise=noise, seed=seed)
    nodes = list(range(1, 14))
    path.write_bytes(uff_bytes(grid_datasets(freq, H, response_nodes=nodes, reference_nodes=[1], binary=True,
                                             positions_m=dict(zip(nodes, x)))))


def _mac(a, b) -> float:
    return float((a @ b) ** 2 / ((a @ a) * (b @ b)))


def timing(tmp: Path, noise: float) -> None:
    frf = tmp / "bench.uff"
    write(frf, noise, seed=1)
    argv = ["modal", str(frf), "--out", str(tmp / "m.csv"), "--shapes-out", str(tmp / "s.csv"), "--quiet"]
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            assert main(argv) == 0
        times.append(time.perf_counter() - t0)
    print(f"rotor-id modal, in process (first run includes imports): {', '.join(f'{t:.2f}' for t in times)} s; "
          f"load average {os.getloadavg()}")
    from rotor_id.plots_ema import frf_comparison_png, stabilisation_chart_png

    t0 = time.perf_counter()
    frf_set = read_uff(frf)
    t1 = time.perf_counter()
    ident = identify_modes(frf_set)
    t2 = time.perf_counter()
    stabilisation_chart_png(ident), frf_comparison_png(ident)
    t3 = time.perf_counter()
    print(f"warm stages: read_uff {t1 - t0:.3f} s, identify_modes {t2 - t1:.3f} s, two figures {t3 - t2:.3f} s; "
          f"load average {os.getloadavg()}")
    for extra, label in (([], "without figures"), (["--figures", str(tmp / "figs")], "with --figures")):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "rotor_id.cli", *argv, *extra], check=True,
                       stdout=subprocess.DEVNULL, env={**os.environ, "OMP_NUM_THREADS": "1"})
        print(f"rotor-id modal {label}, cold subprocess (interpreter start and imports included): "
              f"{time.perf_counter() - t0:.2f} s; load average {os.getloadavg()}")


def recovery(tmp: Path, noise: float, n_seeds: int) -> None:
    x, f_true, phi = truth()
    f, z, s, shapes, astd = [], [], [], [], []
    for seed in range(n_seeds):
        write(tmp / "r.uff", noise, seed=1000 + seed)
        ident = identify_modes(read_uff(tmp / "r.uff"))
        if len(ident.modes) != 4:
            print(f"seed {seed}: {len(ident.modes)} modes found, left out {[p.reason for p in ident.left_out]}")
            continue
        f.append([m.frequency_hz for m in ident.modes])
        z.append([m.damping_ratio for m in ident.modes])
        s.append([m.std_hz for m in ident.modes])
        shapes.append([m.shape for m in ident.modes])
        astd.append([m.amplitude_std for m in ident.modes])
    f, z, s, shapes, astd = map(np.array, (f, z, s, shapes, astd))
    print(f"\nrecovery over {len(f)} noise draws (noise {100 * noise:g} % of RMS):")
    print(" mode  true Hz   max|f err| %   min MAC    max|zeta err| %   scatter Hz   mean std_hz   "
          "amplitude_std / scatter")
    for k in range(4):
        macs = [_mac(shapes[i, k], phi[:, k]) for i in range(len(f))]
        obs = shapes[:, k].std(axis=0, ddof=1)
        keep = obs > 1e-9
        ratio = np.mean(astd[:, k][:, keep].mean(axis=0) / obs[keep])
        print(f" {k + 1:>4}  {f_true[k]:7.2f}   {np.max(np.abs(f[:, k] / f_true[k] - 1)) * 100:12.4f}   {min(macs):.6f}"
              f"   {np.max(np.abs(z[:, k] / ZETA[k] - 1)) * 100:15.2f}   {f[:, k].std(ddof=1):10.4f}   {s[:, k].mean():11.4f}"
              f"   {ratio:8.2f}")


def _args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--noise", type=float, default=0.005)
    return p.parse_args()


if __name__ == "__main__":
    args = _args()
    with tempfile.TemporaryDirectory() as d:
        timing(Path(d), args.noise)
        recovery(Path(d), args.noise, args.seeds)
