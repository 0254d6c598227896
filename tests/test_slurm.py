"""The workflow on a real single-node SLURM cluster through snakemake-executor-plugin-slurm.

The cluster is brought up on this machine from Debian's packages by
``tests/slurm/cluster.sh`` (root needed: the daemons are started by hand, there is
no systemd) and stopped by PID when the session ends.  The executor plugin is
installed into a private directory put on PYTHONPATH for these Snakemake calls
only: with the plugin installed and ``sbatch`` on PATH but no controller running,
every Snakemake call is ~10 s slower, so the project's environment never carries it.
Skipped, with the reason, where the machine does not allow it (not root, no apt).
Set GRANSTAT_SLURM=0 to skip deliberately.
"""

import os
import re
import shutil
import subprocess
import sys
import time

import pytest

from test_faults import NUMBERS, assert_same_results
from conftest import ROOT, copy_workflow as _copy_workflow, run_snakemake as _snakemake

pytestmark = pytest.mark.workflow
PLUGINS = ["snakemake-executor-plugin-slurm==2.8.0", "snakemake-executor-plugin-slurm-jobstep==0.6.1", "throttler==1.2.3"]
SLURM_ARGS = ["--executor", "slurm", "--jobs", "4", "--slurm-status-command", "squeue", "--slurm-no-account",
              "--slurm-init-seconds-before-status-checks", "2", "--seconds-between-status-checks", "3", "--latency-wait", "5",
              "--default-resources", "slurm_partition=debug", "runtime=30", "mem_mb=1000"]


@pytest.fixture(scope="session")
def slurm_cluster(tmp_path_factory):
    if os.environ.get("GRANSTAT_SLURM") == "0":
        pytest.skip("GRANSTAT_SLURM=0")
    if os.geteuid() != 0:
        pytest.skip("starting slurmctld, slurmd and munged by hand needs root")
    if not (shutil.which("slurmctld") or shutil.which("apt-get")):
        pytest.skip("SLURM is not installed and there is no apt-get to install slurm-wlm")
    state = tmp_path_factory.mktemp("slurm")
    script = ROOT / "tests/slurm/cluster.sh"
    t0 = time.perf_counter()
    start = subprocess.run(["bash", str(script), "start", str(state)], capture_output=True, text=True, timeout=900)
    try:
        assert start.returncode == 0, f"cluster did not start:\n{start.stderr[-3000:]}"
        plugin_dir = state / "plugins"
        pip = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--disable-pip-version-check",
                              "--no-deps", "--target", str(plugin_dir), *PLUGINS], capture_output=True, text=True)
        assert pip.returncode == 0, pip.stderr[-3000:]
        print(f"\nSLURM cluster up in {time.perf_counter() - t0:.1f} s (state in {state})")
        yield {"PYTHONPATH": os.pathsep.join(filter(None, [str(plugin_dir), os.environ.get("PYTHONPATH")]))}
    finally:
        subprocess.run(["bash", str(script), "stop", str(state)], capture_output=True, text=True, timeout=120)


def test_workflow_runs_through_sbatch_and_matches_a_local_run(tmp_path, slurm_cluster, reference_run):
    wd = _copy_workflow(tmp_path)
    t0 = time.perf_counter()
    # every packing, measurement and q-model job through sbatch (the figures are drawn locally from the
    # same numbers and are compared between two local runs by the killed-run test)
    res = _snakemake(wd, *NUMBERS, *SLURM_ARGS, "--configfile", "config/ci.yaml", timeout=1800, env=slurm_cluster)
    elapsed = time.perf_counter() - t0
    out = res.stdout + res.stderr
    assert res.returncode == 0, out[-5000:]
    submitted = set(re.findall(r"submitted with SLURM jobid (\d+)", out))
    logs = sorted((wd / "results/logs/pack").rglob("*.log"))
    assert logs and submitted
    for log in logs:  # each pack job ran under sbatch and recorded its $SLURM_JOB_ID
        job = re.search(r"^job (\S+):", log.read_text(), re.M).group(1)
        assert job in submitted, (log, job, submitted)
    print(f"\nSLURM run of the CI config: {elapsed:.0f} s, {len(submitted)} sbatch jobs")
    assert_same_results(wd, reference_run, every_output=False)
