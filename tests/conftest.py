"""Shared fixtures: the Table I robot standing on four feet; a robot that is not shipped."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from tests.table1 import AddTable1

MASS = 12.4
INERTIA = np.diag([0.067, 0.272, 0.324])
FEET = np.array(
    [[0.19, 0.15, 0.0], [0.19, -0.15, 0.0], [-0.19, 0.15, 0.0], [-0.19, -0.15, 0.0]]
)


@pytest.fixture(scope="session")
def table1_model():
    """The QuadrupedModel of the paper's robot, read from its plant."""
    return AddTable1().model


@pytest.fixture
def robot():
    return {"mass": MASS, "inertia": INERTIA.copy(), "feet": FEET.copy()}


def qp_of_schedule(A, b, x_ref, state_weights, w_f, schedule, N_face, b_face):
    """The QP (30) of the full prediction ``X = A f + b`` for a contact schedule, by its
    dense formulas on the stance columns of A (the MPC's stance columns and constraint
    rows): ``H = 2 (As^T W As + W_f)``, ``g = 2 As^T W (b - x_ref)``."""
    from drake_qmpc.core.mpc_qp import constraint_rows, stance_columns
    from drake_qmpc.core.qp_backends import QpData

    schedule = np.asarray(schedule, dtype=bool)
    K = schedule.shape[1]
    columns = stance_columns(schedule)
    n = len(columns) // 3
    C, d = constraint_rows(N_face, b_face, n)
    As = np.asarray(A)[:, columns]
    W = np.diag(np.tile(state_weights, K))
    H = 2.0 * (As.T @ W @ As + np.diag(np.tile(w_f, n)))
    return QpData(H=0.5 * (H + H.T), g=2.0 * As.T @ W @ (b - x_ref), C=C, d=d,
                  columns=columns)


def has_robots_extra() -> bool:
    """True if the ``robots`` extra is installed (example-robot-data and trimesh)."""
    import importlib.util

    from drake_qmpc.errors import ConfigError
    from drake_qmpc.robots.spec import example_robot_data_root

    try:
        example_robot_data_root()
    except ConfigError:
        return False
    return importlib.util.find_spec("trimesh") is not None


#: Skips a test of the real robots where the robots extra is not installed.
requires_robots_extra = pytest.mark.skipif(
    not has_robots_extra(), reason="needs the robots extra: pip install -e '.[robots]'")


def _make_robot_module():
    """scripts/make_robot.py as a module."""
    path = Path(__file__).resolve().parent.parent / "scripts" / "make_robot.py"
    spec = importlib.util.spec_from_file_location("make_robot", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def make_robot(tmp_path):
    """``make_robot(*options) -> Path``: the robot YAML scripts/make_robot.py writes with
    those options (a robot that is not shipped: by default 24 kg, standing at 0.505 m)."""
    module = _make_robot_module()

    def make(*options: str, name: str = "longleg") -> Path:
        out = tmp_path / name
        assert module.main(["--out", str(out), "--name", name, *options]) == 0
        return out / f"{name}.yaml"

    return make
