"""The UFF reader (rotor_id.io.uff) on files written by pyuff: kinds, directions, positions, errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rotor_id.errors import InputError
from rotor_id.io.uff import read_uff
from rotor_id.synthetic_frf import frf_dataset, grid_datasets, uff_bytes

FREQ = np.arange(0.0, 1000.0, 5.0)
X = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
NODES = [11, 12, 13, 14, 15]


def _accelerance() -> np.ndarray:
    """A smooth made-up accelerance (n_f, 5, 1): one resonance at 400 Hz, a different residue per node."""
    w, wr = 2 * np.pi * FREQ[:, None], 2 * np.pi * 400.0
    residues = np.array([1.0, 0.3, -0.6, 0.3, 1.0])[None, :]
    return (-(w**2) * residues / (wr**2 - w**2 + 2j * 0.01 * wr * w))[:, :, None]


def _write(path: Path, sets) -> Path:
    path.write_bytes(uff_bytes(sets))
    return path


@pytest.mark.parametrize("binary", [False, True], ids=["ascii-58", "binary-58b"])
def test_grid_positions_and_values(tmp_path, binary):
    H = _accelerance()
    path = _write(tmp_path / "a.uff", grid_datasets(FREQ, H, response_nodes=NODES, reference_nodes=[11], binary=binary,
                                                     positions_m=dict(zip(NODES, X))))
    frf = read_uff(path)
    assert frf.H.shape == (FREQ.size, 5, 1) and frf.kind == "accelerance" and frf.source_kinds == ("accelerance",)
    assert frf.response_nodes == tuple(NODES) and frf.reference_nodes == (11,) and frf.direction == 2
    np.testing.assert_allclose(frf.frequencies_hz, FREQ)
    np.testing.assert_allclose(frf.H, H, rtol=1e-5, atol=1e-12 * np.abs(H).max())  # ASCII: 12 significant digits
    np.testing.assert_allclose(frf.response_positions_m, X, atol=1e-6)
    assert frf.notes == ()


@pytest.mark.parametrize("kind, power", [("receptance", 2), ("mobility", 1)])
def test_other_kinds_converted_to_accelerance(tmp_path, kind, power):
    """Receptance x (i w)^2 and mobility x (i w) give the accelerance (written independently as such)."""
    H = _accelerance()
    w = 2 * np.pi * FREQ
    with np.errstate(divide="ignore", invalid="ignore"):
        other = np.where(w[:, None, None] > 0, H / (1j * w[:, None, None]) ** power, 0.0)
    sets = [frf_dataset(FREQ, other[:, j, 0], response=(n, 3), reference=(11, 3), kind=kind, binary=True)
            for j, n in enumerate(NODES)]
    frf = read_uff(_write(tmp_path / "k.uff", sets), positions_m=dict(zip(NODES, X)))
    assert frf.source_kinds == (kind,) and frf.direction == 3
    np.testing.assert_allclose(frf.H[1:], H[1:], rtol=1e-9)


def test_dataset_164_length_unit(tmp_path):
    import pyuff

    units = pyuff.prepare_164(units_code=5, units_description="mm", temp_mode=1, length=1000.0, force=1000.0,
                              temp=1.0, temp_offset=273.15)
    sets = [units] + grid_datasets(FREQ, _accelerance(), response_nodes=NODES, reference_nodes=[11], binary=True,
                                   positions_m=dict(zip(NODES, 1000.0 * X)))
    frf = read_uff(_write(tmp_path / "mm.uff", sets))
    np.testing.assert_allclose(frf.response_positions_m, X, atol=1e-9)


def test_other_directions_left_out_with_a_note(tmp_path):
    H = _accelerance()
    sets = grid_datasets(FREQ, H, response_nodes=NODES, reference_nodes=[11], binary=True, positions_m=dict(zip(NODES, X)))
    sets += [frf_dataset(FREQ, H[:, j, 0], response=(n, 1), reference=(11, 1), binary=True) for j, n in enumerate(NODES)]
    sets += [frf_dataset(FREQ, H[:, 0, 0], response=(12, 5), reference=(11, 2), binary=True)]
    sets += [frf_dataset(FREQ, np.abs(H[:, 0, 0]).astype(complex), response=(12, 2), reference=(11, 2), func_type=6)]
    frf = read_uff(_write(tmp_path / "d.uff", sets))
    assert frf.H.shape == (FREQ.size, 5, 1) and frf.direction == 2
    notes = " | ".join(frf.notes)
    assert "5 FRF record(s) with response direction 1 and reference direction 1 left out" in notes
    assert "response direction 5 and reference direction 2" in notes
    assert "function type 6" in notes


def test_negative_direction_flips_the_sign(tmp_path):
    H = _accelerance()
    sets = [frf_dataset(FREQ, H[:, j, 0] * (-1 if n == 13 else 1), response=(n, -2 if n == 13 else 2), reference=(11, 2))
            for j, n in enumerate(NODES)]
    frf = read_uff(_write(tmp_path / "s.uff", sets), positions_m=dict(zip(NODES, X)))
    np.testing.assert_allclose(frf.H, H, rtol=1e-5, atol=1e-9 * np.abs(H).max())


def test_missing_node_position_names_dataset_and_node(tmp_path):
    positions = dict(zip(NODES, X))
    del positions[14]
    path = _write(tmp_path / "m.uff", grid_datasets(FREQ, _accelerance(), response_nodes=NODES, reference_nodes=[11],
                                                     binary=True, positions_m=positions))
    with pytest.raises(InputError, match=r"dataset 58 .*response node 14.*node 14 has no position") as err:
        read_uff(path)
    assert str(path) in str(err.value)
    frf = read_uff(path, positions_m={14: 0.75})  # the option supplies it
    np.testing.assert_allclose(frf.response_positions_m, X, atol=1e-6)


def test_bad_files(tmp_path):
    garbage = tmp_path / "g.uff"
    garbage.write_text("this is not a universal file\n")
    with pytest.raises(InputError, match="g.uff"):
        read_uff(garbage)
    with pytest.raises(InputError, match="no such file"):
        read_uff(tmp_path / "missing.uff")
    import pyuff

    nodes_only = _write(tmp_path / "n.uff", [pyuff.prepare_15(node_nums=[1], def_cs=[0], disp_cs=[0], color=[1],
                                                              x=[0.0], y=[0.0], z=[0.0])])
    with pytest.raises(InputError, match="no usable FRF"):
        read_uff(nodes_only)


def test_incomplete_grid_and_duplicate_pair(tmp_path):
    H = _accelerance()
    sets = [frf_dataset(FREQ, H[:, 0, 0], response=(11, 2), reference=(11, 2)),
            frf_dataset(FREQ, H[:, 1, 0], response=(12, 2), reference=(11, 2)),
            frf_dataset(FREQ, H[:, 1, 0], response=(11, 2), reference=(12, 2))]
    with pytest.raises(InputError, match="missing response/reference pairs 12/12"):
        read_uff(_write(tmp_path / "i.uff", sets), positions_m={11: 0.0, 12: 0.25})
    sets = [frf_dataset(FREQ, H[:, 0, 0], response=(11, 2), reference=(11, 2))] * 2
    with pytest.raises(InputError, match="second FRF of the same pair"):
        read_uff(_write(tmp_path / "dup.uff", sets), positions_m={11: 0.0})


def test_positions_from_dataset_2411(tmp_path):
    import pyuff

    nodes = pyuff.prepare_2411(node_nums=NODES, def_cs=[0] * 5, disp_cs=[0] * 5, color=[1] * 5,
                               x=list(X), y=[0.0] * 5, z=[0.0] * 5)
    sets = [nodes] + grid_datasets(FREQ, _accelerance(), response_nodes=NODES, reference_nodes=[11], binary=True)
    frf = read_uff(_write(tmp_path / "n2411.uff", sets))
    np.testing.assert_allclose(frf.response_positions_m, X, atol=1e-12)


def test_direction_default_and_chosen(tmp_path):
    """Y and Z records in one file: the default takes the direction with more records; direction=3 takes Z."""
    H = _accelerance()
    sets = grid_datasets(FREQ, H, response_nodes=NODES, reference_nodes=[11], direction=2, binary=True,
                         positions_m=dict(zip(NODES, X)))
    sets += grid_datasets(FREQ, 2 * H[:, :3], response_nodes=NODES[:3], reference_nodes=[11], direction=3, binary=True)
    frf = read_uff(_write(tmp_path / "yz.uff", sets))
    assert frf.direction == 2 and len(frf.response_nodes) == 5
    assert any("response direction 3 and reference direction 3 left out" in n for n in frf.notes)
    z = read_uff(tmp_path / "yz.uff", direction=3)
    assert z.direction == 3 and z.response_nodes == tuple(NODES[:3])
    np.testing.assert_allclose(z.H, 2 * H[:, :3])
    with pytest.raises(InputError, match="direction must be 2"):
        read_uff(tmp_path / "yz.uff", direction=1)
