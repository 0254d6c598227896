#!/usr/bin/env python3
"""One-command set-up and run, needing only Python 3.11 and pip.

    python3 run.py paper      # create .venv if needed, then the paper-scale `snakemake all`
    python3 run.py test       # create .venv if needed, then the test suite (pytest)
    python3 run.py ci         # the small CI configuration of the workflow
    python3 run.py bench      # every benchmark in bench/, with its defaults
    python3 run.py bench engine 8 0   # one benchmark (bench/engine.py) with its arguments
    python3 run.py setup      # only the set-up: .venv with granstat (then .venv/bin/granstat)

Extra arguments are passed on (to snakemake, pytest, or the one benchmark named).
"""

import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
STAMP = VENV / ".granstat-installed"


def ensure_venv() -> None:
    """Create .venv and install granstat with its test extra, once per change of
    pyproject.toml or constraints.txt."""
    if sys.version_info[:2] < (3, 11):
        sys.exit(f"granstat needs Python >= 3.11, this is {sys.version.split()[0]}")
    pyproject, constraints = ROOT / "pyproject.toml", ROOT / "constraints.txt"
    wanted = pyproject.read_text() + constraints.read_text()
    if STAMP.exists() and STAMP.read_text() == wanted:
        return
    if not (BIN / "python").exists():
        print(f"creating {VENV}", flush=True)
        venv.EnvBuilder(with_pip=True).create(VENV)
    pip = [str(BIN / "python"), "-m", "pip", "install", "--disable-pip-version-check", "-q"]
    # the exact versions that produced the published results (constraints.txt), so a fresh
    # machine reproduces the bytes; pyproject.toml keeps ranges for library users
    subprocess.run(pip + ["-e", f"{ROOT}[test]", "-c", str(constraints)], check=True)
    STAMP.write_text(wanted)


def main() -> int:
    if len(sys.argv) < 2 or sys.argv[1] not in {"paper", "test", "ci", "bench", "setup"}:
        print(__doc__)
        return 2
    task, extra = sys.argv[1], sys.argv[2:]
    ensure_venv()
    if task == "setup":
        print(f"granstat is installed in {VENV}: run {BIN / 'granstat'} --help, or activate the venv with "
              f"`source {BIN / 'activate'}`")
        return 0
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}")
    cores = str(os.cpu_count() or 1)
    if task == "paper":
        cmd = [str(BIN / "snakemake"), "--cores", cores, "all", *extra]
    elif task == "ci":
        cmd = [str(BIN / "snakemake"), "--cores", cores, "all", *extra, "--configfile", "config/ci.yaml"]
    elif task == "test":
        cmd = [str(BIN / "python"), "-m", "pytest", *extra]
    else:
        scripts = {s.stem: s for s in sorted((ROOT / "bench").glob("*.py"))}
        if extra and extra[0] not in scripts:
            print(f"run.py bench: no benchmark {extra[0]!r}; choose one of {', '.join(scripts)}", file=sys.stderr)
            return 2
        runs = [(scripts[extra[0]], extra[1:])] if extra else [(s, []) for s in scripts.values()]
        for script, args in runs:
            print(f"== {script.name}", flush=True)
            rc = subprocess.call([str(BIN / "python"), str(script), *args], cwd=ROOT, env=env)
            if rc:
                print(f"run.py bench: bench/{script.name} failed (exit status {rc})", file=sys.stderr)
                return rc
        return 0
    return subprocess.call(cmd, cwd=ROOT, env=env)


if __name__ == "__main__":
    sys.exit(main())
