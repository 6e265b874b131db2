"""Drive the robot live: ``qmpc drive`` (:class:`LiveDriver`, :func:`Drive`).

The robot runs in real time in a live Meshcat page (bound to localhost; its URL is printed),
its diagram built with ``command_input=True`` so that the diagram's ``command``
(:data:`~drake_qmpc.core.layout.COMMAND`) and ``gait`` (an index into
:data:`~drake_qmpc.core.gait.GAIT_NAMES`) input ports drive the reference. A loop advances
the simulator in small steps (:data:`STEP_S`), and before each step reads the page's
controls and fixes those two ports:

- sliders: v_x, v_y, yaw rate, body height (:data:`SLIDERS`);
- buttons, with their keys: one per gait (keys 1-8), Stop (Esc), Zero velocity (Space),
  camera follow on/off (C), and W/S, A/D, Q/E that step v_x, v_y and the yaw rate (and
  move the sliders, so the page shows the command);
- a gamepad, where the browser gives one (``Meshcat.GetGamepad()``): the left stick sets
  v_x and v_y, the right stick the yaw rate (each beyond a dead zone overrides its slider).

The camera follows the robot (from behind and above its heading, each :data:`STEP_S`).
A requested gait starts at the next phase-consistent instant (the reference generator's
switch rule). The run ends at Stop, after ``duration`` seconds if one is given, or at a
fall; ``record`` writes the run's folder (``replay.html`` recorded from the logs with
:func:`drake_qmpc.run.replay.RecordReplay`, ``metrics.json``, ``log.npz``, plots).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import Simulator
from threadpoolctl import threadpool_limits

from drake_qmpc.core.command import describe_limits
from drake_qmpc.core.fall import FallCriteria
from drake_qmpc.core.gait import GAIT_NAMES
from drake_qmpc.core.layout import COMMAND
from drake_qmpc.core.modes import LIE_DOWN, LOCOMOTION, MODES, STAND_UP
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.diagram.control import MakeCommandMode
from drake_qmpc.errors import ConfigError
from drake_qmpc.run.artifacts import StagedDir, check_latest, default_out_dir, update_latest
from drake_qmpc.run.metrics import run_metrics
from drake_qmpc.run.replay import RecordReplay, replay_tracks
from drake_qmpc.run.runner import (
    ControllerRun,
    _write_controller,
    controllers_of,
    prepare_scenario,
)
from drake_qmpc.simulate import ReadResult, SetInitialState

__all__ = ["BUTTONS", "SLIDERS", "STEP_S", "Drive", "LiveDriver"]

#: Simulated time advanced between two reads of the controls [s].
STEP_S = 0.05

#: Slider label -> COMMAND entry it sets.
SLIDERS = {
    "v_x [m/s]": "v_x",
    "v_y [m/s]": "v_y",
    "yaw rate [rad/s]": "yaw_rate",
    "height [m]": "height",
}
#: Slider steps, by COMMAND entry.
_SLIDER_STEP = {"v_x": 0.05, "v_y": 0.05, "yaw_rate": 0.05, "height": 0.005}
#: The keyboard's steps: button label, key code, COMMAND entry, step.
_STEP_BUTTONS = (
    ("faster (W)", "KeyW", "v_x", +0.1),
    ("slower (S)", "KeyS", "v_x", -0.1),
    ("left (A)", "KeyA", "v_y", +0.05),
    ("right (D)", "KeyD", "v_y", -0.05),
    ("turn left (Q)", "KeyQ", "yaw_rate", +0.1),
    ("turn right (E)", "KeyE", "yaw_rate", -0.1),
)
#: The other buttons and their key codes.
BUTTONS = {"Stop (Esc)": "Escape", "Zero velocity (Space)": "Space",
           "Camera follow (C)": "KeyC", "E-stop (X)": "KeyX", "Resume (R)": "KeyR",
           "Lie down (L)": "KeyL", "Stand up (U)": "KeyU"}
#: Gamepad stick dead zone, in [0, 1].
_DEAD_ZONE = 0.12


def _gait_button(i: int, name: str) -> tuple[str, str | None]:
    """The button label and key of the ``i``-th gait (keys 1..9)."""
    return (f"{name} ({i + 1})", f"Digit{i + 1}") if i < 9 else (name, None)


@dataclass
class DriveStatus:
    """What the loop reports after each step."""

    t: float  # simulated time [s]
    command: np.ndarray  # the COMMAND fixed on the port
    gait: str  # the gait requested
    v_heading: np.ndarray  # the true [v_x, v_y, yaw rate] in the heading frame
    fell: bool
    mode: str = "locomotion"  # the controller's mode (drake_qmpc.core.modes)


class LiveDriver:
    """A simulation driven from a Meshcat page, one small step at a time.

    Args:
        scenario: the scenario (its robot, controller, plant, limits); its reference is
            ignored, the diagram follows its ``command`` and ``gait`` ports.
        meshcat: the live Meshcat to draw into and read the controls from.
        gait: the gait to start in (a name of ``GAIT_NAMES``).
        follow: the camera starts following the robot.

    Raises:
        ConfigError: an unknown gait.
    """

    def __init__(self, scenario, *, meshcat, gait: str = "trot", follow: bool = True):
        if gait not in GAIT_NAMES:
            raise ConfigError(f"--gait: unknown gait {gait!r}; choose one of "
                              f"{', '.join(GAIT_NAMES)}")
        self.meshcat = meshcat
        self.gait_names = tuple(GAIT_NAMES)
        self._layout = COMMAND
        mode = MakeCommandMode(scenario)
        self.limits = mode.limits
        self.qd = MakeQuadrupedDiagram(scenario, meshcat=meshcat, command_input=True)
        self.simulator = Simulator(self.qd.diagram)
        self.context = self.simulator.get_mutable_context()
        SetInitialState(self.qd, self.context)
        self.qd.monitor.SetCriteria(self.qd.monitor.GetMyMutableContextFromRoot(self.context),
                                    FallCriteria(), stop_on_fall=True)
        self._command_port = self.qd.diagram.GetInputPort("command")
        self._gait_port = self.qd.diagram.GetInputPort("gait")
        self._estop_port = self.qd.diagram.GetInputPort("e_stop")
        self._request_port = self.qd.diagram.GetInputPort("mode_request")
        # The e-stop (X: pressed, damping; R: released, locomotion requested once).
        self.e_stop = False
        self.request = -1
        # Standing at the robot's base height (the command mode's default).
        self.command = np.array(mode.default, dtype=float)
        self.gait = gait
        self.follow = follow
        self.stopped = False
        self._clicks: dict[str, int] = {}
        self._history: list[tuple[float, np.ndarray]] = []  # (t, command fixed from t)
        self._add_controls()
        self._fix_ports()
        self.simulator.Initialize()

    # -- the page's controls -------------------------------------------------------------
    def _range(self, entry: str) -> tuple[float, float]:
        sl = getattr(self._layout, entry)
        lo, hi = float(self.limits.lower()[sl][0]), float(self.limits.upper()[sl][0])
        return lo, hi

    def _add_controls(self) -> None:
        m = self.meshcat
        for label, entry in SLIDERS.items():
            lo, hi = self._range(entry)
            value = float(np.clip(self.command[getattr(self._layout, entry)][0], lo, hi))
            m.AddSlider(label, lo, hi, _SLIDER_STEP[entry], value)
        for i, name in enumerate(self.gait_names):
            label, key = _gait_button(i, name)
            m.AddButton(label, key) if key else m.AddButton(label)
        for label, key in BUTTONS.items():
            m.AddButton(label, key)
        for label, key, _, _ in _STEP_BUTTONS:
            m.AddButton(label, key)
        self._clicks = {name: 0 for name in m.GetButtonNames()}

    def _new_clicks(self, label: str) -> int:
        n = self.meshcat.GetButtonClicks(label)
        new = n - self._clicks.get(label, 0)
        self._clicks[label] = n
        return new

    def read_controls(self) -> None:
        """Read the sliders, buttons and gamepad into :attr:`command`, :attr:`gait`,
        :attr:`follow` and :attr:`stopped`."""
        m, L = self.meshcat, self._layout
        for label, key, entry, step in _STEP_BUTTONS:
            n = self._new_clicks(label)
            if n:
                lo, hi = self._range(entry)
                slider = next(s for s, e in SLIDERS.items() if e == entry)
                m.SetSliderValue(slider, float(np.clip(m.GetSliderValue(slider) + n * step,
                                                       lo, hi)))
        if self._new_clicks("Zero velocity (Space)"):
            for slider, entry in SLIDERS.items():
                if entry != "height":
                    m.SetSliderValue(slider, 0.0)
        for slider, entry in SLIDERS.items():
            self.command[getattr(L, entry)] = m.GetSliderValue(slider)
        self._read_gamepad()
        for i, name in enumerate(self.gait_names):
            if self._new_clicks(_gait_button(i, name)[0]):
                self.gait = name
        if self._new_clicks("Camera follow (C)") % 2:
            self.follow = not self.follow
        if self._new_clicks("Stop (Esc)"):
            self.stopped = True
        if self._new_clicks("E-stop (X)"):
            self.e_stop = True
        if self._new_clicks("Resume (R)"):
            self.e_stop, self.request = False, LOCOMOTION
        if self._new_clicks("Lie down (L)"):
            self.request = LIE_DOWN
        if self._new_clicks("Stand up (U)"):  # from lying: then locomotion by itself
            self.e_stop, self.request = False, STAND_UP

    def _read_gamepad(self) -> None:
        pad = self.meshcat.GetGamepad()
        if pad.index is None or len(pad.axes) < 4:
            return
        L = self._layout
        # Standard mapping: axes 0, 1 left stick (x right, y down), 2, 3 right stick.
        for axis, entry, sign in ((1, "v_x", -1.0), (0, "v_y", -1.0), (2, "yaw_rate", -1.0)):
            a = float(pad.axes[axis])
            if abs(a) > _DEAD_ZONE:
                lo, hi = self._range(entry)
                scale = hi if sign * a > 0 else -lo
                self.command[getattr(L, entry)] = sign * a * scale

    # -- the simulation ------------------------------------------------------------------
    def _fix_ports(self) -> None:
        self._command_port.FixValue(self.context, self.command)
        self._gait_port.FixValue(self.context, [float(self.gait_names.index(self.gait))])
        self._estop_port.FixValue(self.context, [1.0 if self.e_stop else 0.0])
        self._request_port.FixValue(self.context, [float(self.request)])
        self.request = -1  # a request is a press, seen by the next mode tick

    def _follow_camera(self) -> None:
        x = self.qd.plant.GetPositions(self.qd.plant.GetMyContextFromRoot(self.context))
        L = self.qd.model.state_layout
        state = self.qd.model.plant_to_state()[:, :x.size] @ x
        p = state[L.p]
        qw, qx, qy, qz = state[L.quat]
        yaw = math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
        h = self.qd.model.nominal_base_height
        target = np.array([p[0], p[1], 0.6 * h])
        back = np.array([-math.cos(yaw), -math.sin(yaw), 0.0])
        side = np.array([math.sin(yaw), -math.cos(yaw), 0.0])
        self.meshcat.SetCameraPose(target + 3.5 * h * back + 2.5 * h * side
                                   + np.array([0.0, 0.0, 2.5 * h]), target)

    def heading_velocity(self) -> np.ndarray:
        """The true [v_x, v_y, yaw rate] in the heading frame (m/s, rad/s)."""
        plant = self.qd.plant
        pc = plant.GetMyContextFromRoot(self.context)
        x = np.concatenate([plant.GetPositions(pc), plant.GetVelocities(pc)])
        s = self.qd.model.plant_to_state() @ x
        L = self.qd.model.state_layout
        qw, qx, qy, qz = s[L.quat]
        yaw = math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
        v, w = s[L.v], s[L.w]
        c, sn = math.cos(yaw), math.sin(yaw)
        return np.array([c * v[0] + sn * v[1], -sn * v[0] + c * v[1], w[2]])

    def fell(self) -> bool:
        return self.qd.monitor.GetFall(self.qd.monitor.GetMyContextFromRoot(self.context))[0]

    def fall_reason(self) -> str:
        """Why the robot fell, in one phrase ("" before a fall)."""
        why = self.qd.monitor.GetFallReason(self.qd.monitor.GetMyContextFromRoot(self.context))
        return why["text"] if why else ""

    def step(self, dt: float = STEP_S) -> DriveStatus:
        """Read the controls, fix the ports and advance ``dt`` [s] of simulated time."""
        self.read_controls()
        self._fix_ports()
        self._history.append((self.context.get_time(), self.command.copy()))
        if not self.stopped and not self.fell():
            self.simulator.AdvanceTo(self.context.get_time() + dt)
        if self.follow:
            self._follow_camera()
        return DriveStatus(t=self.context.get_time(), command=self.command.copy(),
                           gait=self.gait, v_heading=self.heading_velocity(),
                           fell=self.fell(), mode=self.mode())

    def mode(self) -> str:
        """The controller's mode now (``locomotion``, ``damping``, ``passive``)."""
        m = self.qd.modes.GetOutputPort("mode").Eval(
            self.qd.modes.GetMyContextFromRoot(self.context))
        return {v: k for k, v in MODES.items()}.get(int(m[0]), "?")

    def run(self, *, duration: float | None = None, realtime: float = 1.0,
            on_step: Callable[[DriveStatus], None] | None = None) -> DriveStatus:
        """Step until Stop, a fall, or ``duration`` [s] of simulated time.

        Args:
            realtime: target ratio of simulated to wall-clock time (0: as fast as possible).
        """
        self.simulator.set_target_realtime_rate(float(realtime))
        with threadpool_limits(limits=1):  # small matrices: a multi-threaded BLAS contends
            status = self.step(0.0)
            while not (self.stopped or status.fell
                       or (duration is not None and status.t >= duration - 1e-9)):
                dt = STEP_S if duration is None else min(STEP_S, duration - status.t)
                status = self.step(dt)
                if on_step is not None:
                    on_step(status)
        return status

    def result(self):
        """The run's :class:`~drake_qmpc.simulate.SimulationResult` so far, with the
        commands the loop fixed as the log ``command`` (each held from its time on)."""
        result = ReadResult(self.qd, self.context)
        if self._history:
            result.logs["command"] = {"t": np.array([t for t, _ in self._history]),
                                      "x": np.array([c for _, c in self._history])}
        return result

    def close(self) -> None:
        """Remove the controls from the page."""
        self.meshcat.DeleteAddedControls()


def _check_drive_options(*, gait: str, controller: str, duration: float | None,
                         realtime: float) -> None:
    if gait not in GAIT_NAMES:
        raise ConfigError(f"--gait: unknown gait {gait!r}; choose one of {', '.join(GAIT_NAMES)}")
    if len(controllers_of(controller)) != 1:
        raise ConfigError(f"--controller: drive one controller at a time, got {controller!r}")
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise ConfigError(f"--duration must be a positive number of seconds, got {duration}")
    if not (math.isfinite(realtime) and realtime >= 0):
        raise ConfigError(f"--realtime must be >= 0, got {realtime}")


def _drive_scenario(robot: str | None, controller: str, weights: str | Path | None = None):
    """The standing scenario of ``robot`` with ``controller`` (and a ``--weights`` file over
    it), named ``drive[-<robot>]``."""
    sc = prepare_scenario("stand", robot=robot, weights=weights)
    sc = dataclasses.replace(sc, name=f"drive-{Path(str(robot)).stem}" if robot else "drive")
    return sc.with_controller(controller)


def _open_stage(name: str, controller: str, out: str | Path | None,
                overwrite: bool) -> StagedDir:
    """The run's staged output folder, entered: an unwritable or taken folder is refused
    before driving."""
    fresh = out is None
    out_dir = default_out_dir(name, controller) if fresh else Path(out)
    stage = StagedDir(out_dir, overwrite=overwrite, unique=fresh,
                      option="output folder" if fresh else "--out")
    stage.__enter__()
    if fresh:
        check_latest(out_dir.parent)
    return stage


def _status_printer(print_fn: Callable[[str], None]) -> Callable[[DriveStatus], None]:
    """A step callback that prints the time, gait, velocity and real-time rate every 2 s
    of wall-clock time."""
    last = [time.monotonic(), 0.0]

    def report(status: DriveStatus) -> None:
        now = time.monotonic()
        if now - last[0] >= 2.0:
            rate = (status.t - last[1]) / (now - last[0])
            last[0], last[1] = now, status.t
            v = status.v_heading
            print_fn(f"t {status.t:6.1f} s  {status.gait:<12} v_x {v[0]:+.2f} "
                     f"v_y {v[1]:+.2f} m/s  yaw rate {v[2]:+.2f} rad/s  "
                     f"(x{rate:.2f} real time)"
                     + ("" if status.mode == "locomotion" else f"  [{status.mode}]"))

    return report


def _record(driver: LiveDriver, sc, controller: str, stage: StagedDir, *,
            update_link: bool, print_fn: Callable[[str], None]) -> Path:
    """Write the driven run's folder (metrics, logs, plots, ``replay.html``) and commit it."""
    result = driver.result()
    run = ControllerRun(controller=controller, scenario=sc, result=result,
                        metrics=run_metrics(result, scenario=sc, controller=controller))
    run.replay_html = RecordReplay(replay_tracks({controller: run}))
    _write_controller(stage.path, run)
    committed = stage.commit()
    if update_link:
        update_latest(committed)
    print_fn(f"wrote {committed}/ (replay.html)")
    return committed


def Drive(
    *,
    robot: str | None = None,
    gait: str = "trot",
    controller: str = "proposed",
    duration: float | None = None,
    record: bool = False,
    out: str | Path | None = None,
    overwrite: bool = False,
    realtime: float = 1.0,
    port: int | None = None,
    weights: str | Path | None = None,
    print_fn: Callable[[str], None] = print,
) -> Path | None:
    """``qmpc drive``: build, print the page's URL, drive until Stop, optionally record.

    Returns:
        The run's folder with ``record``, else None.
    """
    _check_drive_options(gait=gait, controller=controller, duration=duration,
                         realtime=realtime)
    sc = _drive_scenario(robot, controller, weights)
    params = MeshcatParams(host="localhost")
    if port is not None:
        params.port = int(port)
    meshcat = Meshcat(params)
    stage = _open_stage(sc.name, controller, out, overwrite) if record else None
    try:
        driver = LiveDriver(sc, meshcat=meshcat, gait=gait)
        print_fn(f"qmpc drive: open {meshcat.web_url()} (sliders and buttons under "
                 "'Open Controls'; keys W/S A/D Q/E, 1-8 gaits, Space zero, C camera, "
                 "Esc stop)")
        print_fn(f"qmpc drive: {describe_limits(sc.command_limits)} (the robot's; "
                 "command_limits in a --weights file changes them)")
        try:
            status = driver.run(duration=duration, realtime=realtime,
                                on_step=_status_printer(print_fn))
        except KeyboardInterrupt:
            status = None
        if status is not None and status.fell:
            print_fn(f"qmpc drive: the robot fell at t = {status.t:.2f} s "
                     f"({driver.fall_reason()})")
        driver.close()
        if stage is None:
            return None
        return _record(driver, sc, controller, stage, update_link=out is None,
                       print_fn=print_fn)
    finally:
        if stage is not None:
            stage.__exit__(None, None, None)
