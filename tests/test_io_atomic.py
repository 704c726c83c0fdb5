"""The one atomic writer: whole or nothing, inputs protected, ordinary permissions."""

from __future__ import annotations

import os
import stat

import pytest

from rotor_id.errors import InputError
from rotor_id.io.atomic import write_file, write_folder, write_into_folder


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_folder_and_files_get_ordinary_permissions(tmp_path, umask_022):
    out = write_folder({"a.txt": b"1", "sub/b.txt": b"2"}, tmp_path / "out")
    assert _mode(out) == 0o755 and _mode(out / "sub") == 0o755
    assert _mode(out / "a.txt") == 0o644 and _mode(out / "sub" / "b.txt") == 0o644


def test_into_folder_keeps_other_files_and_uses_ordinary_permissions(tmp_path, umask_022):
    (tmp_path / "keep.txt").write_text("x")
    written = write_into_folder({"fig.png": b"png"}, tmp_path)
    assert [p.name for p in written] == ["fig.png"] and (tmp_path / "keep.txt").read_text() == "x"
    assert _mode(tmp_path / "fig.png") == 0o644
    new = write_into_folder({"fig.png": b"png"}, tmp_path / "new")
    assert _mode(new[0].parent) == 0o755
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left behind


def test_write_file_is_0644_and_refuses_to_overwrite(tmp_path, umask_022):
    path = write_file(tmp_path / "r.toml", b"a = 1\n")
    assert _mode(path) == 0o644
    with pytest.raises(InputError, match="exists already"):
        write_file(path, b"b = 2\n")
    os.chmod(path, 0o600)
    write_file(path, b"b = 2\n", overwrite=True)
    assert path.read_bytes() == b"b = 2\n" and _mode(path) == 0o600  # a replaced file keeps its bits


def test_inputs_are_protected(tmp_path):
    src = tmp_path / "in" / "rotor.toml"
    src.parent.mkdir()
    src.write_text("x")
    with pytest.raises(InputError, match="overwrite the input"):
        write_folder({"a": b"1"}, tmp_path / "in", protect=[src])
    with pytest.raises(InputError, match="overwrite the input"):
        write_into_folder({"rotor.toml": b"1"}, tmp_path / "in", protect=[src])
    assert src.read_text() == "x"


def test_a_file_where_a_folder_is_wanted_is_bad_input(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(InputError, match="folder"):
        write_into_folder({"a": b"1"}, tmp_path / "f")
