"""The README's bash blocks as a user runs them (shared by tests/test_user_path.py and tests/test_reproduce.py).

A block's user steps are its commands without the set-up (``python -m venv``, activating it,
``pip install``: the test's own environment is that set-up) and without the test command
(``python -m pytest``: this suite). :func:`run` runs a command as a subprocess in a folder of its own
and fails on a non-zero exit, a traceback or an internal error.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
#: Set-up steps of a README block (the environment the tests run in is that set-up) and the suite itself.
SKIPPED_STEPS = (r"python3? -m venv\b", r"\. \.venv/bin/activate", r"pip install\b", r"python3? -m pytest\b")


def env() -> dict[str, str]:
    """This interpreter's scripts first on PATH (``rotor-id`` as installed), no inherited warning filters."""
    return {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}",
            "PYTHONWARNINGS": ""}


def run(args, cwd: Path, timeout: float = 900.0, shell: bool = False) -> subprocess.CompletedProcess:
    done = subprocess.run(["bash", "-c", args] if shell else [str(a) for a in args], cwd=cwd, env=env(),
                          capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    what = args if shell else " ".join(map(str, args))
    assert done.returncode == 0, f"{what}: exit {done.returncode}\n{done.stderr[-3000:]}"
    for bad in ("Traceback", "internal error"):
        assert bad not in done.stderr, f"{what}: {bad}\n{done.stderr[-3000:]}"
    return done


def bash_blocks() -> list[str]:
    return re.findall(r"^```bash[ \t]*\n(.*?)^```", README.read_text(encoding="utf-8"), flags=re.S | re.M)


def user_steps(block: str) -> str:
    """The block's commands joined by ``&&``, its set-up steps and the test command left out."""
    steps = [s.strip() for line in block.splitlines() if line.strip() for s in line.split("&&")]
    return " && ".join(s for s in steps if not any(re.match(p, s) for p in SKIPPED_STEPS))


BLOCKS = bash_blocks()
#: The blocks with something a user runs (the test command's block is set-up only: CI runs it).
RUN_BLOCKS = [b for b in BLOCKS if user_steps(b)]
#: The README's main job (the first block: install and run ``rotor-id reproduce`` on the bundled data).
MAIN_JOB = user_steps(RUN_BLOCKS[0])
