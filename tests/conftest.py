"""Shared fixtures."""

from __future__ import annotations

import numpy as np
import pytest

import redres


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def paper_scenario() -> redres.Scenario:
    return redres.load_scenario("paper-circle")


@pytest.fixture(scope="session")
def paper_problem(paper_scenario: redres.Scenario) -> redres.Problem:
    return redres.build_problem(paper_scenario)
