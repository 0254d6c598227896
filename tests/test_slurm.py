"""The workflow on a real single-node SLURM cluster through snakemake-executor-plugin-slurm.

Runs only where GRANSTAT_SLURM_CONF names a running cluster's config (``.ci/run`` starts one
with ``tests/slurm/cluster.sh`` when the machine allows it); skipped with the reason otherwise.
Checks that the jobs went through sbatch (each pack log records its $SLURM_JOB_ID) and that
every packing and table equals a local run's.
"""

import os
import re
import shutil
import subprocess

import pytest

from test_workflow import SNAKEMAKE, _copy_workflow, _snakemake
from test_faults import assert_same_results  # noqa: E402

CONF = os.environ.get("GRANSTAT_SLURM_CONF")
pytestmark = [pytest.mark.workflow,
              pytest.mark.skipif(not CONF, reason="no SLURM cluster (GRANSTAT_SLURM_CONF unset; see .ci/run)")]

SLURM_ARGS = ["--executor", "slurm", "--jobs", "4", "--slurm-status-command", "squeue", "--slurm-no-account",
              "--slurm-init-seconds-before-status-checks", "2", "--latency-wait", "5",
              "--default-resources", "slurm_partition=debug", "runtime=30", "mem_mb=1000"]


def test_workflow_runs_through_sbatch_and_matches_a_local_run(tmp_path):
    assert shutil.which("sbatch"), "sbatch not on PATH"
    slurm = _copy_workflow(tmp_path / "slurm")
    local = _copy_workflow(tmp_path / "local")
    res = _snakemake(slurm, *SLURM_ARGS, "all", "--configfile", "config/ci.yaml", timeout=1800)
    assert res.returncode == 0, (res.stdout + res.stderr)[-5000:]
    submitted = set(re.findall(r"submitted with SLURM jobid (\d+)", res.stdout + res.stderr))
    logs = sorted((slurm / "results/logs/pack").rglob("*.log"))
    assert logs
    for log in logs:
        job = re.search(r"^job (\S+):", log.read_text(), re.M).group(1)
        assert job.isdigit() and job in submitted, (log, job)
    res = _snakemake(local, "--cores", "2", "all", "--configfile", "config/ci.yaml")
    assert res.returncode == 0, res.stderr[-3000:]
    assert_same_results(slurm, local)
