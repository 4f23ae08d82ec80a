"""Fixtures shared by the test files."""

import pytest

from kinematics import Robot


@pytest.fixture(scope="session")
def robots():
    """Library robots by name, loaded once per session (their kernels come from the disk cache)."""
    cache: dict[str, Robot] = {}

    def get(name: str) -> Robot:
        if name not in cache:
            cache[name] = Robot.load(name)
        return cache[name]

    return get
