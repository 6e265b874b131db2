"""The logs of a simulation: named columns, the body pose they hold, and ``log.npz``.

A simulation's logs (:attr:`drake_qmpc.simulate.SimulationResult.logs`) map a signal's name to
``{"t": (N,), "x": (N, n)}``. :func:`log_columns` is the one place that names the columns of
each signal (from :mod:`drake_qmpc.core.layout`); everything else here selects columns by
those names.

``log.npz`` holds every signal as ``<name>_t`` (N,) and ``<name>_x`` (N, n) arrays, and
``columns``, a JSON string naming the columns of each ``<name>_x`` (:func:`write_log`,
:func:`read_log`).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from drake_qmpc.core.layout import LOG_LAYOUTS
from drake_qmpc.core.metrics import rpy_of_quaternions

__all__ = [
    "BODY_POSE_SOURCES",
    "Logs",
    "body_pose",
    "log_columns",
    "read_log",
    "select_columns",
    "write_log",
]

#: name -> {"t": (N,), "x": (N, n)}, as SimulationResult holds them.
Logs = Mapping[str, Mapping[str, np.ndarray]]

#: Logs :func:`body_pose` reads, and what each holds.
BODY_POSE_SOURCES = {
    "plant_state": "true state (the plant's)",
    "body_state": "estimated state (the state estimator's output)",
    "body_reference": "reference",
}


def log_columns(name: str, width: int, layouts: Mapping | None = None) -> list[str]:
    """Names of the ``width`` columns of the log ``name``, from its layout in ``layouts``
    (a robot's: :func:`drake_qmpc.core.layout.log_layouts`, as
    ``SimulationResult.log_layouts`` holds them; by default
    :data:`drake_qmpc.core.layout.LOG_LAYOUTS`, the canonical joint names).

    A log without a layout, or whose width differs from its layout's, gets the names
    ``<name>_0``, ``<name>_1``, ...
    """
    layout = (LOG_LAYOUTS if layouts is None else layouts).get(name)
    if layout is not None and layout.size == width:
        return list(layout.columns)
    return [f"{name}_{i}" for i in range(width)]


def _series(logs: Logs, name: str) -> tuple[np.ndarray, np.ndarray]:
    if name not in logs:
        raise KeyError(f"no log {name!r}; logged: {', '.join(logs) or '(none)'}")
    t = np.asarray(logs[name]["t"], dtype=float)
    x = np.asarray(logs[name]["x"], dtype=float)
    if x.ndim != 2:  # a 1-D signal logged as (N,)
        x = x.reshape(t.size, -1) if x.size else np.zeros((t.size, 0))
    return t, x


def select_columns(logs: Logs, name: str, columns: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """The columns named ``columns`` (see :func:`log_columns`) of the log ``name``.

    Returns:
        t (N,) [s] and x (N, len(columns)).

    Raises:
        KeyError: the log is missing, or has no column of one of these names.
    """
    t, x = _series(logs, name)
    names = log_columns(name, x.shape[1])
    missing = [c for c in columns if c not in names]
    if missing:
        raise KeyError(f"log {name!r} has no column {', '.join(missing)}")
    return t, x[:, [names.index(c) for c in columns]]


def body_pose(logs: Logs, source: str = "plant_state") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position and roll-pitch-yaw of the body from one of the logs.

    Args:
        logs: a simulation's logs.
        source: ``"plant_state"`` (the true state: base position and quaternion),
            ``"body_state"`` (the estimator's) or ``"body_reference"``; see
            :data:`BODY_POSE_SOURCES`.

    Returns:
        t (N,) [s], p_WB (N, 3) [m], roll-pitch-yaw (N, 3) [rad]. The reference's yaw is
        continuous; the others' are wrapped to [-pi, pi].
    """
    if source not in BODY_POSE_SOURCES:
        raise ValueError(f"source must be one of {sorted(BODY_POSE_SOURCES)}, got {source!r}")
    if source == "plant_state":
        t, pose = select_columns(logs, source, ["x", "y", "z", "qw", "qx", "qy", "qz"])
        return t, pose[:, 0:3], rpy_of_quaternions(pose[:, 3:7])
    t, pose = select_columns(logs, source, ["x", "y", "z", "roll", "pitch", "yaw"])
    return t, pose[:, 0:3], pose[:, 3:6]


def write_log(path: Path, logs: Logs, layouts: Mapping | None = None) -> None:
    """Write the logs to ``path`` (``log.npz``) with the names of their columns (from
    ``layouts``, see :func:`log_columns`)."""
    arrays: dict[str, np.ndarray] = {}
    columns = {}
    for name in logs:
        t, x = _series(logs, name)
        arrays[f"{name}_t"] = t
        arrays[f"{name}_x"] = x
        columns[name] = log_columns(name, x.shape[1], layouts)
    np.savez_compressed(path, columns=np.array(json.dumps(columns)), **arrays)


def read_log(path: Path) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, list[str]]]:
    """Read a ``log.npz`` written by :func:`write_log`.

    Returns:
        The logs (name -> ``{"t", "x"}``), and the names of each log's columns.
    """
    with np.load(path) as data:
        columns = json.loads(str(data["columns"]))
        logs = {name: {"t": data[f"{name}_t"], "x": data[f"{name}_x"]} for name in columns}
    return logs, columns
