"""drake_qmpc.run.logs: column names, selecting by them, the body pose, log.npz."""

import json

import numpy as np
import pytest

from drake_qmpc.run.logs import body_pose, log_columns, read_log, select_columns, write_log
from tests.run.conftest import T


def test_log_columns_name_every_column():
    assert log_columns("body_state", 12)[:6] == ["x", "y", "z", "roll", "pitch", "yaw"]
    plant = log_columns("plant_state", 37)
    assert plant[:7] == ["qw", "qx", "qy", "qz", "x", "y", "z"]
    assert len(set(plant)) == 37  # no name twice
    assert len(log_columns("leg_reference", 52)) == 52
    assert log_columns("solve_info", 10)[0] == "solve_time_s"
    assert log_columns("solve_info", 10)[4] == "n_solves"
    assert log_columns("contact_forces", 12)[2] == "f_FL_z"
    assert log_columns("unknown", 2) == ["unknown_0", "unknown_1"]
    # A known log of another width than its layout gets numbered names, not wrong ones.
    assert log_columns("body_state", 3) == ["body_state_0", "body_state_1", "body_state_2"]


def test_select_columns_by_name(synthetic_logs):
    t, f = select_columns(synthetic_logs, "contact_forces", ["f_RR_z", "f_FL_z", "f_FL_x"])
    assert t.shape == (7,) and f.shape == (7, 3)
    np.testing.assert_array_equal(f[0], [33.0, 30.0, 0.0])
    with pytest.raises(KeyError, match="no column f_XX_z"):
        select_columns(synthetic_logs, "contact_forces", ["f_XX_z"])
    with pytest.raises(KeyError, match="no log 'joint_torques'"):
        select_columns(synthetic_logs, "joint_torques", ["FL_hip_tau"])


def test_body_pose_of_the_plant_state_is_the_true_pose(synthetic_logs):
    t, p, rpy = body_pose(synthetic_logs, "plant_state")
    _, p_est, rpy_est = body_pose(synthetic_logs, "body_state")
    _, p_ref, rpy_ref = body_pose(synthetic_logs, "body_reference")
    np.testing.assert_array_equal(t, T)
    np.testing.assert_allclose(p[:, 0] - p_ref[:, 0], 0.02, atol=1e-12)
    np.testing.assert_allclose(p_est[:, 0] - p_ref[:, 0], 0.05, atol=1e-12)
    # The quaternions of conftest were made from these angles by Drake's RollPitchYaw.
    np.testing.assert_allclose(rpy, rpy_est, atol=1e-12)
    assert rpy[:, 2].min() < 0 < rpy_ref[:, 2].min()  # measured yaw wrapped, reference not
    with pytest.raises(ValueError, match="source"):
        body_pose(synthetic_logs, "joint_torques")


def test_write_and_read_log_keep_arrays_and_column_names(tmp_path, synthetic_logs):
    path = tmp_path / "log.npz"
    write_log(path, synthetic_logs)
    logs, columns = read_log(path)
    assert set(logs) == set(synthetic_logs)
    for name, log in synthetic_logs.items():
        np.testing.assert_array_equal(logs[name]["x"], log["x"])
        np.testing.assert_array_equal(logs[name]["t"], log["t"])
        assert columns[name] == log_columns(name, log["x"].shape[1])
    with np.load(path) as raw:  # readable without this package: plain arrays and JSON
        assert json.loads(str(raw["columns"]))["plant_state"][:4] == ["qw", "qx", "qy", "qz"]
        assert raw["plant_state_x"].shape == (T.size, 37)
