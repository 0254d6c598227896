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
