"""Shared fixtures: the Table I robot standing on four feet."""

import numpy as np
import pytest

MASS = 12.4
INERTIA = np.diag([0.067, 0.272, 0.324])
FEET = np.array(
    [[0.19, 0.15, 0.0], [0.19, -0.15, 0.0], [-0.19, 0.15, 0.0], [-0.19, -0.15, 0.0]]
)


@pytest.fixture
def robot():
    return {"mass": MASS, "inertia": INERTIA.copy(), "feet": FEET.copy()}
