"""The one atomic writer: every output of the package is written whole or not at all.

Three shapes of output, one mechanism (write to a temporary sibling, then
``os.replace`` into place), and ordinary permissions for what lands
(files ``0666``, folders ``0777``, less the process umask; a replaced file
keeps its own bits):

- :func:`write_file` — one file (the TOML writer);
- :func:`write_folder` — a folder replaced whole (``rotor-id reproduce --out``);
- :func:`write_into_folder` — files added to a folder that may hold others
  (``--figures DIR``).

Targets that are inputs (``protect``) are refused with :class:`InputError`
before anything is written.

>>> import tempfile, pathlib, stat
>>> with tempfile.TemporaryDirectory() as tmp:
...     out = pathlib.Path(tmp) / "out"
...     _ = write_folder({"a.txt": b"1", "sub/b.txt": b"2"}, out)
...     sorted(p.relative_to(out).as_posix() for p in out.rglob("*.txt"))
['a.txt', 'sub/b.txt']
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path

from ..errors import InputError

__all__ = ["write_file", "write_folder", "write_into_folder", "refuse_inputs"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def refuse_inputs(targets: Iterable[str | os.PathLike[str]], protect: Iterable[str | os.PathLike[str]], *, label: str) -> None:
    """Raise :class:`InputError` if a target is, or holds, one of the ``protect``\\ ed input paths."""
    guarded = [Path(p).resolve() for p in protect]
    for target in targets:
        t = Path(target).resolve()
        for g in guarded:
            if t == g or t in g.parents:
                raise InputError(f"{label} would overwrite the input {g}: choose another output", file=str(target))


def _fill(folder: Path, files: Mapping[str, bytes]) -> None:
    mode_dir = 0o777 & ~_umask()
    for rel, data in files.items():
        p = folder / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
    for d in [folder, *(p for p in folder.rglob("*") if p.is_dir())]:
        os.chmod(d, mode_dir)  # mkdtemp makes the folder private (0700)


def write_file(path: str | os.PathLike[str], data: bytes, *, overwrite: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically; an existing ``path`` is refused unless ``overwrite``."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise InputError("the file exists already; pass overwrite=True to replace it", file=str(path))
    try:
        mode = path.stat().st_mode & 0o777
    except OSError:
        mode = 0o666 & ~_umask()
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            os.chmod(tmp, mode)  # mkstemp makes it private (0600)
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        if overwrite:
            os.replace(tmp, path)
        else:
            _link_new(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def _link_new(tmp: str, path: Path) -> None:
    """Move ``tmp`` to ``path`` without ever replacing a file that appeared meanwhile."""
    try:
        os.link(tmp, path)  # atomic, and fails if path exists
    except FileExistsError:
        raise InputError("the file exists already; pass overwrite=True to replace it", file=str(path)) from None
    except OSError:  # hard links unsupported here: best effort
        if path.exists():
            raise InputError("the file exists already; pass overwrite=True to replace it", file=str(path)) from None
        os.replace(tmp, path)


def write_folder(files: Mapping[str, bytes], out_dir: str | os.PathLike[str], *, protect: Iterable[str | os.PathLike[str]] = ()) -> Path:
    """Replace the folder ``out_dir`` whole by one holding ``files`` (relative path -> bytes).

    Nothing of an old ``out_dir`` survives a success; a failure leaves it untouched.
    """
    out = Path(out_dir)
    refuse_inputs([out], protect, label="the output folder")
    if out.exists() and not out.is_dir():
        raise InputError("must name a folder, not an existing file", file=str(out))
    parent = out.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=parent))
    try:
        _fill(tmp, files)
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=parent))
            os.replace(out, old / out.name)
            os.replace(tmp, out)
            shutil.rmtree(old)
        else:
            os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def write_into_folder(files: Mapping[str, bytes], out_dir: str | os.PathLike[str], *, protect: Iterable[str | os.PathLike[str]] = ()) -> list[Path]:
    """Add ``files`` (flat names -> bytes) to ``out_dir``, made if missing; other files there are kept.

    Every file is written to a temporary folder first and then renamed over its
    name, so none is left half-written; a missing ``out_dir`` appears whole.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("must name a folder, not an existing file", file=str(out))
    refuse_inputs([out / name for name in files], protect, label="writing")
    try:
        if not out.exists():
            write_folder(files, out)
        else:
            tmp = Path(tempfile.mkdtemp(prefix=".tmp-", dir=out))
            try:
                _fill(tmp, files)
                for name in files:
                    os.replace(tmp / name, out / name)
            finally:
                shutil.rmtree(tmp, ignore_errors=True)
    except OSError as err:
        raise InputError(f"cannot write: {err.strerror or err}", file=str(out)) from None
    return [out / name for name in files]
