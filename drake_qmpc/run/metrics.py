"""The metrics of a run (the content of ``metrics.json``) and their one-screen summary.

What the paper reports in Sec. IV: the maximum and mean tracking errors of x, y, z, roll,
pitch, yaw, and the MPC's solve-time statistics; besides, whether and when the robot fell,
and the simulated and wall-clock times.

Tracking error has one definition, :func:`tracking_from_logs`: the TRUE state (the plant's
base pose) against the body reference. ``qmpc run`` and ``qmpc sweep`` both call it. The
estimated state's error against the same reference is reported beside it
(``tracking_estimated``); with the default perfect estimator the two agree to a few 1e-4.
"""

from __future__ import annotations

import numpy as np

from drake_qmpc.core.command import timeline_at
from drake_qmpc.core.gait import gait_index
from drake_qmpc.core.metrics import (
    TRACKED_COORDINATES,
    TRACKING_UNITS,
    new_solve_rows,
    resample,
    solve_time_stats,
    time_mean,
    tracking_errors,
)
from drake_qmpc.core.modes import MODES, REASONS
from drake_qmpc.core.so3 import wrap_angle
from drake_qmpc.run.logs import BODY_POSE_SOURCES, Logs, body_pose, select_columns
from drake_qmpc.scenario import Scenario

__all__ = [
    "ESTIMATED_COORDINATES",
    "estimation_from_logs",
    "format_summary",
    "run_metrics",
    "solve_stats_from_logs",
    "tracking_from_logs",
    "velocity_from_logs",
]


def tracking_from_logs(logs: Logs, source: str = "plant_state") -> dict:
    """Max and mean absolute errors of the body's pose against the reference.

    The reference (``body_reference``) is interpolated at the sample times of ``source``
    (its yaw is continuous, so this is safe); angles are compared wrapped
    (:func:`drake_qmpc.core.metrics.tracking_errors`).

    Args:
        logs: a simulation's logs.
        source: ``"plant_state"``, the true state (the definition of tracking error used
            everywhere), or ``"body_state"``, the state estimator's output.

    Returns:
        A JSON-ready dict ``{"source": source, "state": "true state (the plant's)" | ...,
        "reference": "body_reference", "units": {"x": "m", ..., "yaw": "rad"},
        "errors": {"x": {"max": .., "mean": ..}, ..., "yaw": {...}}}``; ``errors`` is empty
        if nothing was logged (a run that failed at once).
    """
    if source not in ("plant_state", "body_state"):
        raise ValueError(f"source must be 'plant_state' or 'body_state', got {source!r}")
    t, p, rpy = body_pose(logs, source)
    ref_t, ref_p, ref_rpy = body_pose(logs, "body_reference")
    errors: dict[str, dict[str, float]] = {}
    if t.size and ref_t.size:
        ref = resample(t, ref_t, np.hstack([ref_p, ref_rpy]))
        errors = tracking_errors(t, p, rpy, ref[:, 0:3], ref[:, 3:6])
    return {
        "source": source,
        "state": BODY_POSE_SOURCES[source],
        "reference": "body_reference",
        "units": dict(TRACKING_UNITS),
        "errors": errors,
    }


#: Keys of ``estimation_error`` and their units.
ESTIMATED_COORDINATES = {"x": "m", "y": "m", "z": "m", "vx": "m/s", "vy": "m/s", "vz": "m/s",
                         "roll": "rad", "pitch": "rad", "yaw": "rad"}


def estimation_from_logs(logs: Logs) -> dict:
    """Max and mean absolute errors of the state estimate against the true state.

    The estimate (``body_state``: base position, roll-pitch-yaw, linear velocity in world)
    against the plant's (``plant_state``), at the estimate's sample times (the truth
    interpolated there; both are logged every 10 ms); angles compared wrapped. The mean is
    the time average, as for tracking (:func:`drake_qmpc.core.metrics.tracking_errors`).

    Returns:
        A JSON-ready dict ``{"estimate": "body_state", "truth": "plant_state", "units":
        {...}, "errors": {"x": {"max": .., "mean": ..}, ..., "vx": ..., "yaw": ...}}``
        (``errors`` empty if nothing was logged).
    """
    errors: dict[str, dict[str, float]] = {}
    if "body_state" in logs and "plant_state" in logs:
        t, est = select_columns(logs, "body_state",
                                ["x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw"])
        tt, p, rpy = body_pose(logs, "plant_state")
        _, v = select_columns(logs, "plant_state", ["vx", "vy", "vz"])
        if t.size and tt.size:
            # The true roll-pitch-yaw is interpolated unwrapped (yaw crosses +-pi).
            truth = resample(t, tt, np.hstack([p, v, np.unwrap(rpy, axis=0)]))
            err = np.abs(est - truth)
            err[:, 6:9] = np.abs(wrap_angle(est[:, 6:9] - truth[:, 6:9]))
            mean = time_mean(t, err)
            for i, key in enumerate(ESTIMATED_COORDINATES):
                errors[key] = {"max": float(err[:, i].max()), "mean": float(mean[i])}
    return {"estimate": "body_state", "truth": "plant_state",
            "units": dict(ESTIMATED_COORDINATES), "errors": errors}


def velocity_from_logs(logs: Logs, scenario: Scenario) -> dict | None:
    """Commanded and actual mean velocity of a run that follows a command timeline.

    Both are ``[v_x, v_y, yaw_rate]`` in the body's heading frame (the frame of its yaw)
    [m/s, m/s, rad/s], time-averaged over the window where the timeline commands a motion
    (a nonzero v_x, v_y or yaw rate; if it never does, from its first gait other than
    ``stand``): "commanded" is the body reference's (the command after its acceleration
    limits and smoothing, drake_qmpc.core.command) in the reference's heading, "actual" the
    TRUE state's (the plant's) in its own heading.

    Returns:
        ``{"commanded_mean": [3], "actual_mean": [3], "window_s": [t0, t1], "frame":
        "heading", "units": [...]}``, or None for a run without a command timeline.
    """
    if not scenario.has_command or "plant_state" not in logs:
        return None
    t, x = select_columns(logs, "plant_state", ["vx", "vy", "wz"])
    _, _, rpy = body_pose(logs, "plant_state")
    if t.size < 2:
        return None
    params = scenario.reference
    commands = [timeline_at(params, ti) for ti in t]
    moving = np.array([np.any(u[:3] != 0.0) for u, _ in commands])
    if not moving.any():
        moving = np.array([g != gait_index("stand") for _, g in commands])
    if not moving.any():
        return None
    ref_t, ref = select_columns(logs, "body_reference", ["vx", "vy", "wz", "yaw"])
    ref = resample(t, ref_t, ref)

    def heading(v, yaw):
        c, s = np.cos(yaw), np.sin(yaw)
        return np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1], v[:, 2]],
                        axis=1)

    window = np.flatnonzero(moving)
    sl = slice(window[0], window[-1] + 1)
    actual = time_mean(t[sl], heading(x[sl], rpy[sl, 2]))
    commanded = time_mean(t[sl], heading(ref[sl, :3], ref[sl, 3]))
    return {"commanded_mean": [float(v) for v in commanded],
            "actual_mean": [float(v) for v in actual],
            "window_s": [float(t[sl][0]), float(t[sl][-1])], "frame": "heading",
            "units": ["m/s", "m/s", "rad/s"]}


def solve_stats_from_logs(logs: Logs) -> dict:
    """MPC solve-time statistics (:func:`~drake_qmpc.core.metrics.solve_time_stats`) from
    the ``solve_info`` log: one entry per logged solve, fallbacks counted from its flags."""
    _, info = select_columns(logs, "solve_info", ["solve_time_s", "fallback", "n_solves"])
    new = new_solve_rows(info[:, 2])
    return solve_time_stats(info[new, 0], int(np.count_nonzero(info[new, 1] > 0.5)))


def mode_changes_from_logs(logs: Logs) -> list[dict]:
    """Every change of the controller's mode in the ``mode`` log (sampled at 100 Hz; the
    time is the change's own): ``[{"t", "mode", "reason"}]``, the first the starting mode."""
    x = np.asarray(logs.get("mode", {}).get("x", np.zeros((0, 3)))).reshape(-1, 3)
    names = {v: k for k, v in MODES.items()}
    changes, last = [], None
    for mode, reason, t in x:
        key = (int(mode), int(reason), float(t))
        if key != last:
            changes.append({"t": round(key[2], 4), "mode": names.get(key[0], str(key[0])),
                            "reason": REASONS.get(key[1], str(key[1]))})
            last = key
    return changes


def run_metrics(result, *, scenario: Scenario, controller: str) -> dict:
    """The content of ``metrics.json`` for one simulated controller.

    Args:
        result: a :class:`drake_qmpc.simulate.SimulationResult` (only its fields are read).
        scenario: the scenario as simulated.
        controller: ``"proposed"`` or ``"convex"``.

    Returns:
        A JSON-ready dict: ``scenario``, ``controller``, ``fell``, ``fall_time_s``,
        ``fall_reason`` (:meth:`~drake_qmpc.systems.monitors.FallMonitor.GetFallReason`),
        ``sim_time_s``, ``wall_time_s``, ``rtf`` (real-time factor, sim / wall),
        ``tracking`` (the true state's errors, :func:`tracking_from_logs`),
        ``tracking_estimated`` (the estimate's), ``velocity`` (commanded and actual mean
        velocity of a command timeline, :func:`velocity_from_logs`; None without one),
        ``estimator`` (its kind),
        ``estimation_error`` (the estimate against the truth,
        :func:`estimation_from_logs`), ``mpc`` (:func:`solve_stats_from_logs`),
        ``torque_faults``, ``modes`` (every mode change and its reason,
        :func:`mode_changes_from_logs`), and the settings that matter to compare runs
        (horizon, dt, seed, duration).
    """
    wall = float(result.wall_time_s)
    torque_info = np.asarray(result.logs.get("torque_info", {}).get("x", np.zeros((0, 2))))
    return {
        "scenario": scenario.name,
        "controller": controller,
        "fell": bool(result.fell),
        "fall_time_s": None if result.fall_time_s is None else float(result.fall_time_s),
        "fall_reason": result.fall_reason,
        "duration_s": float(scenario.sim_duration()),
        "sim_time_s": float(result.sim_time_s),
        "wall_time_s": wall,
        "rtf": float(result.sim_time_s) / wall if wall > 0 else None,
        "tracking": tracking_from_logs(result.logs, "plant_state"),
        "tracking_estimated": tracking_from_logs(result.logs, "body_state"),
        "velocity": velocity_from_logs(result.logs, scenario),
        "estimator": scenario.estimator.kind,
        "estimation_error": estimation_from_logs(result.logs),
        "mpc": solve_stats_from_logs(result.logs),
        "torque_faults": int(torque_info[-1, 0]) if torque_info.size else 0,
        "modes": mode_changes_from_logs(result.logs),
        "horizon": int(scenario.mpc.horizon),
        "mpc_dt_s": float(scenario.mpc.dt),
        "seed": int(scenario.sensor_noise.seed),
    }


# --------------------------------------------------------------------------------------
# Summary
# --------------------------------------------------------------------------------------


def _fmt(value, spec: str) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return format(value, spec)


def _max_mean(errors: dict, key: str) -> str | None:
    if key not in errors:
        return None
    return f"{errors[key]['max']:.3f} / {errors[key]['mean']:.3f}"


def format_summary(metrics: dict[str, dict]) -> str:
    """A one-screen table of the metrics, one column per controller.

    The tracking rows are the true state's errors (``tracking``); a last line says so.

    Args:
        metrics: controller -> the :func:`run_metrics` dict.
    """
    rows: list[tuple[str, list[str]]] = []
    cols = list(metrics.values())

    def row(label: str, get, spec: str = ".3f") -> None:
        rows.append((label, [_fmt(get(m), spec) for m in cols]))

    row("fell", lambda m: m["fell"])
    row("fall time [s]", lambda m: m["fall_time_s"], ".2f")
    row("sim time [s]", lambda m: m["sim_time_s"], ".2f")
    row("wall time [s]", lambda m: m["wall_time_s"], ".1f")
    row("real-time factor", lambda m: m["rtf"], ".2f")
    for key in TRACKED_COORDINATES:
        row(
            f"{key} error max/mean [{TRACKING_UNITS[key]}]",
            lambda m, k=key: _max_mean(m["tracking"]["errors"], k),
            "s",
        )
    row("MPC solves", lambda m: m["mpc"]["solves"], "d")
    row(
        "solve mean/p50 [ms]",
        lambda m: (
            None
            if m["mpc"]["mean_ms"] is None
            else f"{m['mpc']['mean_ms']:.3f} / {m['mpc']['p50_ms']:.3f}"
        ),
        "s",
    )
    row(
        "solve p99/max [ms]",
        lambda m: (
            None
            if m["mpc"]["p99_ms"] is None
            else f"{m['mpc']['p99_ms']:.3f} / {m['mpc']['max_ms']:.3f}"
        ),
        "s",
    )
    row("solves < 0.1 ms", lambda m: m["mpc"]["frac_under_0_1ms"], ".1%")
    row("fallbacks", lambda m: m["mpc"]["fallbacks"], "d")
    head = ["", *metrics]
    w0 = max(len(r[0]) for r in rows)
    widths = [max(len(head[i + 1]), *(len(r[1][i]) for r in rows)) for i in range(len(cols))]
    lines = ["  ".join([" " * w0, *(h.rjust(w) for h, w in zip(head[1:], widths))])]
    lines.append("-" * len(lines[0]))
    for label, values in rows:
        lines.append("  ".join([label.ljust(w0), *(v.rjust(w) for v, w in zip(values, widths))]))
    lines.append("errors: the true (plant) state against the reference")
    return "\n".join(lines)
