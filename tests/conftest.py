"""Shared fixtures and helpers: small static packings from the engine, built once per
session; a copy of the workflow and a snakemake runner for the workflow tests."""

import _thread
import os
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from granstat.engine import PackingParams, make_packing


ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = Path(sys.executable).with_name("snakemake")


def copy_workflow(dest: Path) -> Path:
    """The workflow (Snakefile, workflow/, config/, profiles/) copied into ``dest``."""
    for name in ("Snakefile", "workflow", "config", "profiles"):
        src = ROOT / name
        (shutil.copytree if src.is_dir() else shutil.copy)(src, dest / name)
    return dest


def run_snakemake(cwd: Path, *args: str, timeout: int = 900, env: dict | None = None) -> subprocess.CompletedProcess:
    full_env = {**os.environ, **(env or {})}
    return subprocess.run([str(SNAKEMAKE), *args], cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          env=full_env)


@pytest.fixture
def ctrl_c_after():
    """``arm(seconds)``: Ctrl-C, as a terminal sends it, that many seconds later (a timer thread
    raises KeyboardInterrupt in the main thread).  SIGINT gets Python's default handler for the
    test, whatever the suite started with: a background job starts with SIGINT ignored, and
    then an interrupt of the main thread does nothing."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timers = []

    def arm(seconds: float) -> None:
        timers.append(threading.Timer(seconds, _thread.interrupt_main))
        timers[-1].start()

    yield arm
    for timer in timers:
        timer.cancel()
        timer.join()
    signal.signal(signal.SIGINT, previous)


@pytest.fixture(scope="session")
def small_params() -> PackingParams:
    return PackingParams(n=150, width=8.0, protocol="fire")


@pytest.fixture(scope="session")
def small_packing(small_params):
    return make_packing(small_params, seed=7)


@pytest.fixture(scope="session")
def small_packings(small_params):
    return [make_packing(small_params, seed=s) for s in range(4)]


@pytest.fixture(scope="session")
def reference_run(tmp_path_factory):
    """The CI configuration of the workflow, run once, uninterrupted, on 2 cores."""
    wd = copy_workflow(tmp_path_factory.mktemp("reference"))
    res = run_snakemake(wd, "--cores", "2", "all", "--configfile", "config/ci.yaml")
    assert res.returncode == 0, res.stderr[-5000:]
    return wd
