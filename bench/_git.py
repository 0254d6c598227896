"""The repository's git, for the benchmarks that compare this tree with another revision."""

from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def git(who: str, *args: str, text: bool = True) -> str | bytes:
    """The output of ``git -C <repository> ARGS``; if git fails, exits with one line naming
    ``who`` (the calling script), the command and git's own reason."""
    res = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=text)
    if res.returncode:
        err = res.stderr if text else res.stderr.decode(errors="replace")
        why = (err.strip().splitlines() or ["not a revision of this repository"])[-1]
        raise SystemExit(f"{who}: git {' '.join(args)}: {why}")
    return res.stdout.strip() if text else res.stdout
