"""Shared fixtures: small static packings from the engine, built once per session."""

import pytest

from granstat.engine import PackingParams, make_packing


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
    from test_workflow import _copy_workflow, _snakemake

    wd = _copy_workflow(tmp_path_factory.mktemp("reference"))
    res = _snakemake(wd, "--cores", "2", "all", "--configfile", "config/ci.yaml")
    assert res.returncode == 0, res.stderr[-5000:]
    return wd
