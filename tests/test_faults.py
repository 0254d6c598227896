"""The workflow under faults: killed mid-run, other core counts and batch sizes, bad data,
and a packing that fails the static criterion.  Nothing computed is lost or silently wrong."""

import os
import signal
import subprocess
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from conftest import SNAKEMAKE, copy_workflow as _copy_workflow, run_snakemake as _snakemake

pytestmark = pytest.mark.workflow


def _realizations(wd: Path) -> dict:
    """(ensemble, index) -> {dataset: array, attrs: dict} over every packing file."""
    out = {}
    for path in sorted((wd / "results/packings").rglob("*.h5")):
        with h5py.File(path) as f:
            for name, g in f["realizations"].items():
                key = (path.parent.name, int(name))
                assert key not in out, f"realization {key} duplicated"
                out[key] = ({k: g[k][()] for k in g}, dict(g.attrs))
    return out


NUMBERS = ["results/tables/paper_comparison.csv", "results/tables/table2_ncnb.csv"]
"""The targets that make every number of the paper comparison and Table II: every packing, its
measurement and the q-model runs (threads: 2), without the figures, which only draw them."""


def assert_same_results(a: Path, b: Path, *, every_output: bool = True) -> None:
    """Every packing (dataset contents and attributes), table and figure of run ``a`` equals
    reference run ``b``'s; with ``every_output``, ``a`` has every table and figure ``b`` has (else
    ``a`` made a subset of them, e.g. :data:`NUMBERS`)."""
    ra, rb = _realizations(a), _realizations(b)
    assert sorted(ra) == sorted(rb)
    for key in ra:
        (da, aa), (db, ab) = ra[key], rb[key]
        assert aa == ab, key
        for k in da:
            np.testing.assert_array_equal(da[k], db[k], err_msg=f"{key} {k}")
    compared = 0
    for sub in ("tables", "figures"):
        fa = sorted(p.relative_to(a) for p in (a / "results" / sub).glob("*"))
        fb = sorted(p.relative_to(b) for p in (b / "results" / sub).iterdir())
        assert fa == fb if every_output else set(fa) <= set(fb), (fa, fb)
        for rel in fa:
            assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel
        compared += len(fa)
    assert compared > 0


def test_killed_run_resumes_and_equals_an_uninterrupted_run(tmp_path, reference_run):
    wd = _copy_workflow(tmp_path)
    proc = subprocess.Popen([str(SNAKEMAKE), "--cores", "2", "all", "--configfile", "config/ci.yaml"], cwd=wd,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    packs = wd / "results/packings"
    deadline = time.time() + 300
    while time.time() < deadline and len(list(packs.rglob("batch*.h5"))) < 1:
        time.sleep(0.2)
    n_done = len(list(packs.rglob("batch*.h5")))
    os.killpg(proc.pid, signal.SIGKILL)  # the whole Snakemake process tree, mid-ensemble
    proc.wait()
    assert 1 <= n_done < 3, f"kill landed at the wrong moment ({n_done} batches done)"
    # the kill may land mid-write; leave such a temporary for sure, for an output the rerun writes
    killed_writer = wd / "results/tables/.paper_comparison.csv.k1ll3d.tmp.csv"
    killed_writer.parent.mkdir(parents=True, exist_ok=True)
    killed_writer.write_text("partial")
    # a killed Snakemake leaves its lock: the documented recovery is --unlock, then rerun
    assert _snakemake(wd, "--unlock", "all", "--configfile", "config/ci.yaml").returncode == 0
    res = _snakemake(wd, "--cores", "2", "all", "--configfile", "config/ci.yaml")  # profile: --rerun-incomplete
    assert res.returncode == 0, res.stderr[-5000:]
    assert not list((wd / "results").rglob("*.tmp*"))
    assert_same_results(wd, reference_run)


def test_core_count_and_batch_size_do_not_change_any_result(tmp_path, reference_run):
    wd = _copy_workflow(tmp_path)
    cfg = yaml.safe_load(open(wd / "config/ci.yaml"))
    cfg["batch_size"] = 2  # the reference uses 3
    (wd / "config/ci.yaml").write_text(yaml.safe_dump(cfg))
    # every packing and number on one core, the q-model's two threads included (the figures, drawn
    # from the same numbers, are compared between two runs by the killed-run test)
    res = _snakemake(wd, "--cores", "1", *NUMBERS, "--configfile", "config/ci.yaml")
    assert res.returncode == 0, res.stderr[-5000:]
    assert len(list((wd / "results/packings/amorphous").glob("*.h5"))) == 3
    assert_same_results(wd, reference_run, every_output=False)


@pytest.mark.parametrize("damage", ["truncated", "foreign", "unbalanced"])
def test_bad_packing_file_stops_with_its_name(tmp_path, reference_run, damage):
    wd = _copy_workflow(tmp_path)
    import shutil

    shutil.copytree(reference_run / "results", wd / "results")
    bad = wd / "results/packings/amorphous/batch0001.h5"
    if damage == "truncated":
        data = bad.read_bytes()
        bad.write_bytes(data[: len(data) // 3])
    elif damage == "unbalanced":  # a well-formed file whose forces have the other sign: not measured
        with h5py.File(bad, "r+") as f:
            for g in f["realizations"].values():
                g["contact_force"][...] = -g["contact_force"][()]
    else:
        bad.unlink()
        with h5py.File(bad, "w") as f:
            f["data"] = np.arange(10)
    os.utime(bad, (time.time() + 5, time.time() + 5))
    res = _snakemake(wd, "--cores", "2", "all", "--configfile", "config/ci.yaml")
    out = res.stdout + res.stderr
    assert res.returncode != 0
    assert "granstat [measure]" in out and "batch0001.h5" in out
    if damage == "unbalanced":
        assert "not static" in out
    assert "Traceback" not in out
    # the damaged batch's measurement is not left behind to be aggregated
    assert not (wd / "results/measure/amorphous/batch0001.h5").exists()


def test_packing_that_fails_the_static_criterion_is_never_measured(tmp_path):
    wd = _copy_workflow(tmp_path)
    cfg = yaml.safe_load(open(wd / "config/ci.yaml"))
    cfg["engine"] = {**cfg["engine"], "max_steps": 3000}  # CI's deposition kept: merged over config.yaml
    (wd / "config/ci.yaml").write_text(yaml.safe_dump(cfg))
    res = _snakemake(wd, "--cores", "2", "results/measure/amorphous/batch0000.h5", "--configfile", "config/ci.yaml")
    out = res.stdout + res.stderr
    assert res.returncode != 0
    assert "amorphous/00000" in out and "residual" in out
    assert not (wd / "results/packings/amorphous/batch0000.h5").exists()
    assert not (wd / "results/measure/amorphous/batch0000.h5").exists()
