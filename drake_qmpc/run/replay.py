"""Replays a researcher can show: one Meshcat scene recorded from the logs of one or more runs.

:func:`RecordReplay` draws each run's robot from its logged true state (``plant_state``),
side by side (offset laterally when there are several: ``--controller both`` shows both
robots in one replay), and writes a self-contained ``replay.html`` (``Meshcat.StaticHtml``)
with:

- the camera following the robots: the page moves the camera and its orbit target with a
  marker recorded at the robots' mean position (press F in the page to stop or resume
  following; the mouse still orbits and zooms);
- a reference "ghost": a translucent copy of the robot at the body reference's pose, its
  legs at the reference's joint angles (``leg_reference``), and a line tracing the
  reference path on the ground;
- a colored sphere above each robot, named in a legend in the page's corner;
- optionally (``forces=True``) arrows at the feet: the measured contact forces (red, the
  plant's, ``foot_forces``) and the MPC's planned ones (green, ``contact_forces``).

Recording from the logs, after the simulation, keeps the visualizer out of the simulated
diagram, and lets runs simulated one after the other share a scene.
"""

from __future__ import annotations

import html as html_lib
import json
import logging
import re
from collections.abc import Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    Cylinder,
    Meshcat,
    MeshcatParams,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Sphere,
)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.framework import DiagramBuilder

from drake_qmpc.core.constants import GRAVITY
from drake_qmpc.core.leg_kinematics import LEG_NAMES
from drake_qmpc.robots.loading import AddQuadruped
from drake_qmpc.run.logs import Logs, select_columns

__all__ = ["FOLLOW_PATH", "RecordReplay", "ReplayTrack", "track_offsets"]

#: The Meshcat path of the marker the page's camera follows (the robots' mean position).
FOLLOW_PATH = "/follow"
#: Colors of the robots' markers, in order.
_MARKER_RGBA = ((0.12, 0.47, 0.71, 1.0), (1.0, 0.5, 0.05, 1.0), (0.17, 0.63, 0.17, 1.0),
                (0.58, 0.40, 0.74, 1.0))
#: Opacity of the reference ghost.
_GHOST_OPACITY = 0.3
_MARKER_CSS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd")


@dataclass
class ReplayTrack:
    """One run to draw: its label (a controller's name), scenario and logs."""

    label: str
    scenario: object  # drake_qmpc.scenario.Scenario
    logs: Logs


def track_offsets(n: int, spacing: float) -> np.ndarray:
    """Lateral offsets [m] of ``n`` robots ``spacing`` apart, centered on the path: (n,)."""
    return (np.arange(n) - 0.5 * (n - 1)) * float(spacing)


@contextmanager
def _quiet_drake_info():
    """Hide Drake's "Meshcat listening at http://..." line: the replay is a file, not a URL."""
    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        yield
    finally:
        logger.setLevel(level)


def _path_name(label: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]", "_", label) or "robot"


class _RobotScene:
    """One robot drawn by its own MeshcatVisualizer under ``/drake/<prefix>``."""

    def __init__(self, meshcat, scenario, prefix: str, *, opacity: float = 1.0,
                 show_world: bool = True):
        builder = DiagramBuilder()
        added = AddQuadruped(builder, scenario.robot, scenario.plant,
                             payload=scenario.payload, terrain=scenario.terrain)
        self.plant, self.model = added.plant, added.model
        params = MeshcatVisualizerParams()
        params.prefix = prefix  # under /drake
        params.publish_period = 1.0 / 30.0
        self.visualizer = MeshcatVisualizer.AddToBuilder(builder, added.scene_graph, meshcat,
                                                         params)
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = self.plant.GetMyMutableContextFromRoot(self.context)
        self.vis_context = self.visualizer.GetMyContextFromRoot(self.context)
        self.path = f"/drake/{prefix}"
        self._feet = [self.plant.GetFrameByName(f) for f in self.model.foot_frames]
        self.visualizer.ForcedPublish(self.vis_context)  # loads the geometry
        if not show_world:
            # The world's geometry (ground, terrain) is drawn once, by the first robot.
            inspector = added.scene_graph.model_inspector()
            world = self.plant.GetBodyFrameIdOrThrow(self.plant.world_body().index())
            for gid in inspector.GetGeometries(world):
                meshcat.SetProperty(f"{self.path}/{inspector.GetName(gid)}", "visible", False)
        if opacity < 1.0:
            meshcat.SetProperty(self.path, "modulated_opacity", float(opacity))

    def draw(self, x_canonical: np.ndarray, t: float) -> None:
        self.plant.SetPositions(self.plant_context, self.model.state_to_plant_positions(
            x_canonical))
        self.context.SetTime(t)
        self.visualizer.ForcedPublish(self.vis_context)

    def foot_points(self) -> np.ndarray:
        """(4, 3) the feet's lowest points in the plant's world [m] (sphere center - r)."""
        world = self.plant.world_frame()
        p = np.stack([self.plant.CalcPointsPositions(self.plant_context, f, np.zeros(3),
                                                     world).ravel() for f in self._feet])
        p[:, 2] -= self.model.foot_radius
        return p


def _nearest(t_log: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Index of the last sample at or before each of ``t`` (the first one before it)."""
    return np.clip(np.searchsorted(t_log, t + 1e-9, side="right") - 1, 0, t_log.size - 1)


def _reference_states(logs: Logs, layout) -> tuple[np.ndarray, np.ndarray] | None:
    """t (N,) and canonical states (N, n) of the ghost: the body reference's pose, the
    legs at the reference joint angles; None without the logs."""
    if "body_reference" not in logs or "leg_reference" not in logs:
        return None
    t, pose = select_columns(logs, "body_reference", ["x", "y", "z", "roll", "pitch", "yaw"])
    t_leg = np.asarray(logs["leg_reference"]["t"], dtype=float)
    legs = np.asarray(logs["leg_reference"]["x"], dtype=float).reshape(t_leg.size, -1)
    if t.size == 0 or t_leg.size == 0:
        return None
    n_joints = layout.q.stop - layout.q.start
    q_ref = legs[_nearest(t_leg, t), 0:n_joints]  # the layout's q_ref block comes first
    x = np.zeros((t.size, layout.size))
    for k in range(t.size):
        x[k, layout.quat] = RollPitchYaw(pose[k, 3:6]).ToQuaternion().wxyz()
    x[:, layout.p] = pose[:, 0:3]
    x[:, layout.q] = q_ref
    return t, x


def _force_arrows(meshcat, path: str, rgba, radius: float) -> None:
    """An arrow of unit length along its z axis, scaled by the recording."""
    meshcat.SetObject(f"{path}/shaft", Cylinder(radius, 1.0), Rgba(*rgba))
    meshcat.SetTransform(f"{path}/shaft", RigidTransform([0.0, 0.0, 0.5]))
    meshcat.SetObject(f"{path}/tip", Sphere(1.6 * radius), Rgba(*rgba))
    meshcat.SetTransform(f"{path}/tip", RigidTransform([0.0, 0.0, 1.0]))


def _set_arrow(meshcat, path: str, p: np.ndarray, f: np.ndarray, length_per_newton: float,
               t: float) -> None:
    norm = float(np.linalg.norm(f))
    shown = norm > 1.0
    if shown:
        R = RotationMatrix.MakeFromOneVector(f / norm, 2)
        meshcat.SetTransform(path, RigidTransform(R, p), t)
    meshcat.SetProperty(path, "scale", [1.0, 1.0, max(norm * length_per_newton, 1e-4)], t)
    meshcat.SetProperty(path, "visible", shown, t)


def _page_additions(labels: Sequence[str], *, follow: bool, forces: bool, ghost: bool,
                    translucent: Mapping[str, float]) -> str:
    """The legend overlay, the script that keeps the ghosts translucent (``translucent``:
    Meshcat path -> opacity; applied again while their meshes load) and the one that makes
    the camera follow ``FOLLOW_PATH``."""
    rows = [f'<div><span style="color:{_MARKER_CSS[i % len(_MARKER_CSS)]}">&#9679;</span> '
            f"{html_lib.escape(label)}</div>" for i, label in enumerate(labels)]
    if ghost:
        rows.append("<div>translucent: the reference; line: its path</div>")
    if forces:
        rows.append('<div><span style="color:#d62728">&#9646;</span> measured force, '
                    '<span style="color:#2ca02c">&#9646;</span> MPC plan</div>')
    if follow:
        rows.append('<div id="qmpc-follow">camera follows the robot (F: toggle)</div>')
    legend = ('<div id="qmpc-legend" style="position:absolute;left:8px;bottom:8px;'
              "background:rgba(255,255,255,0.85);padding:6px 10px;font:13px sans-serif;"
              'border-radius:4px;z-index:10">' + "".join(rows) + "</div>")
    ghosts = json.dumps({path: float(a) for path, a in translucent.items()})
    legend += """
<script>
// The ghosts' opacity: Meshcat applies it to the materials loaded at the time, so apply it
// again for a while (meshes load asynchronously).
(function () {
  const ghosts = %GHOSTS%;
  let n = 0;
  const timer = setInterval(function () {
    try {
      for (const [path, a] of Object.entries(ghosts)) {
        viewer.scene_tree.find(path.split("/").filter(Boolean))
          .set_property("modulated_opacity", a);
      }
      viewer.set_dirty();
    } catch (err) {}
    if (++n > 20) clearInterval(timer);
  }, 500);
})();
</script>
""".replace("%GHOSTS%", ghosts)
    if not follow:
        return legend
    follow_path = json.dumps([p for p in FOLLOW_PATH.split("/") if p])
    script = """
<script>
// Camera follows the robot: each frame, move the camera and its orbit target by the
// displacement of the recorded follow marker (horizontal only; three.js is y-up).
(function () {
  let last = null, on = true;
  document.addEventListener("keydown", function (e) {
    if (e.key === "f" || e.key === "F") {
      on = !on;
      const el = document.getElementById("qmpc-follow");
      if (el) el.textContent = on ? "camera follows the robot (F: toggle)"
                                  : "camera fixed (F: follow the robot)";
    }
  });
  function tick() {
    try {
      const o = viewer.scene_tree.find(%FOLLOW%).object;
      o.updateMatrixWorld(true);
      const e = o.matrixWorld.elements;
      const p = [e[12], e[13], e[14]];
      if (last !== null && on) {
        const dx = p[0] - last[0], dz = p[2] - last[2];
        if (dx !== 0 || dz !== 0) {
          viewer.camera.position.x += dx; viewer.camera.position.z += dz;
          viewer.controls.target.x += dx; viewer.controls.target.z += dz;
          viewer.set_dirty();
        }
      }
      last = p;
    } catch (err) {}
    requestAnimationFrame(tick);
  }
  requestAnimationFrame(tick);
})();
</script>
""".replace("%FOLLOW%", follow_path)
    return legend + script


@dataclass
class _TrackScene:
    """One track as drawn: its robot, its logged state, its ghost and its force logs."""

    label: str
    name: str  # its Meshcat path name
    robot: _RobotScene
    t: np.ndarray  # (N,) times of the logged true state [s]
    x: np.ndarray  # (N, n) the logged true (canonical) states
    ref: tuple[np.ndarray, np.ndarray] | None  # the ghost's (t, states), see _reference_states
    ghost: _RobotScene | None
    #: "measured" / "planned" -> (t (M,), forces (M, 4, 3) [N]), where logged.
    forces: dict[str, tuple[np.ndarray, np.ndarray]]


def _check_tracks(tracks: Sequence[ReplayTrack], fps: float) -> None:
    if not tracks:
        raise ValueError("RecordReplay needs at least one track")
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be > 0, got {fps}")
    for tr in tracks:
        if "plant_state" not in tr.logs or np.asarray(tr.logs["plant_state"]["t"]).size == 0:
            raise ValueError(f"track {tr.label!r} has no logged plant_state")


def _force_logs(logs: Logs) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The measured (``foot_forces``) and planned (``contact_forces``) forces, where logged."""
    found = {}
    for kind, name in (("measured", "foot_forces"), ("planned", "contact_forces")):
        if name in logs and np.asarray(logs[name]["t"]).size:
            tf = np.asarray(logs[name]["t"], dtype=float)
            found[kind] = (tf, np.asarray(logs[name]["x"], dtype=float).reshape(
                tf.size, len(LEG_NAMES), 3))
    return found


def _add_track(meshcat, tr: ReplayTrack, *, first: bool, ghost: bool) -> _TrackScene:
    """Load the track's robot (and the world, for the first) and its ghost into the scene."""
    prefix = _path_name(tr.label)
    robot = _RobotScene(meshcat, tr.scenario, prefix, show_world=first)
    t = np.asarray(tr.logs["plant_state"]["t"], dtype=float)
    x = np.asarray(tr.logs["plant_state"]["x"], dtype=float)
    ref = _reference_states(tr.logs, robot.model.state_layout) if ghost else None
    ghost_scene = (_RobotScene(meshcat, tr.scenario, f"{prefix}_reference",
                               opacity=_GHOST_OPACITY, show_world=False)
                   if ref is not None else None)
    return _TrackScene(label=tr.label, name=prefix, robot=robot, t=t, x=x, ref=ref,
                       ghost=ghost_scene, forces=_force_logs(tr.logs))


def _place_track(meshcat, scene: _TrackScene, i: int, offset: float, model0, *,
                 forces: bool) -> None:
    """Shift the ``i``-th robot and its ghost ``offset`` [m] sideways, trace the reference
    path on the ground, add its marker and (``forces``) its force arrows."""
    X = RigidTransform([0.0, offset, 0.0])
    meshcat.SetTransform(scene.robot.path, X)
    if scene.ghost is not None:
        meshcat.SetTransform(scene.ghost.path, X)
        p_ref = scene.ref[1][:, model0.state_layout.p].copy()
        p_ref[:, 1] += offset
        p_ref[:, 2] = 0.005
        meshcat.SetLine(f"/reference_path/{scene.name}", p_ref.T, 2.0,
                        Rgba(0.85, 0.1, 0.1, 0.9))
    meshcat.SetObject(f"/markers/{scene.name}", Sphere(0.12 * model0.nominal_base_height),
                      Rgba(*_MARKER_RGBA[i % len(_MARKER_RGBA)]))
    if forces:
        for leg in LEG_NAMES:
            _force_arrows(meshcat, f"/forces/{scene.name}/measured/{leg}",
                          (0.84, 0.15, 0.16, 0.45), 0.012)
            _force_arrows(meshcat, f"/forces/{scene.name}/planned/{leg}",
                          (0.1, 0.7, 0.1, 1.0), 0.005)


def _aim_camera(meshcat, scenes: Sequence[_TrackScene], model0, spacing: float) -> None:
    """Camera: from the front left and above the start, seeing all the robots."""
    p0 = np.mean([s.x[0, model0.state_layout.p] for s in scenes], axis=0)
    center = np.array([p0[0], p0[1], 0.6 * model0.nominal_base_height])
    reach = max(0.9, 3.0 * model0.nominal_base_height) + 0.5 * spacing * (len(scenes) - 1)
    meshcat.SetCameraPose(center + reach * np.array([0.9, -1.3, 0.7]), center)


def _record_track(meshcat, scene: _TrackScene, times: np.ndarray, offset: float, model0, *,
                  forces: bool) -> None:
    """The track's frames at ``times`` [s]: the robot, its marker, its ghost, its arrows."""
    marker_z = 1.6 * model0.nominal_base_height
    weight = model0.mass * GRAVITY
    length_per_newton = 2.0 * model0.nominal_base_height / weight  # m g / 2 -> one height
    idx = _nearest(scene.t, times)
    ref_idx = _nearest(scene.ref[0], times) if scene.ref is not None else None
    f_idx = {kind: _nearest(tf, times) for kind, (tf, _) in scene.forces.items()}
    for k, t in enumerate(times):
        x = scene.x[idx[k]]
        scene.robot.draw(x, float(t))
        p = x[model0.state_layout.p]
        meshcat.SetTransform(f"/markers/{scene.name}", RigidTransform(
            [p[0], p[1] + offset, p[2] + marker_z - model0.nominal_base_height]),
            float(t))
        if scene.ghost is not None:
            scene.ghost.draw(scene.ref[1][ref_idx[k]], float(t))
        if forces:
            feet = scene.robot.foot_points() + np.array([0.0, offset, 0.0])
            for kind, (_, f) in scene.forces.items():
                for j, leg in enumerate(LEG_NAMES):
                    _set_arrow(meshcat, f"/forces/{scene.name}/{kind}/{leg}", feet[j],
                               f[f_idx[kind][k], j], length_per_newton, float(t))


def _record_follow_marker(meshcat, scenes: Sequence[_TrackScene], times: np.ndarray,
                          layout) -> None:
    """The follow marker: the robots' mean horizontal position, at the ground."""
    for t in times:
        ps = [s.x[_nearest(s.t, np.array([t]))[0], layout.p] for s in scenes]
        c = np.mean(ps, axis=0)
        meshcat.SetTransform(FOLLOW_PATH, RigidTransform([c[0], c[1], 0.0]), float(t))


def RecordReplay(
    tracks: Sequence[ReplayTrack],
    *,
    forces: bool = False,
    ghost: bool = True,
    follow: bool = True,
    fps: float = 30.0,
    spacing: float | None = None,
    meshcat=None,
) -> str:
    """Record the runs' robots in one Meshcat scene and return its self-contained page.

    Args:
        tracks: the runs to draw, side by side in this order (along -y to +y).
        forces: draw the measured and planned contact forces at the feet.
        ghost: draw the reference robot (translucent) and trace the reference path.
        follow: the page's camera follows the robots.
        fps: frames per second of the recording.
        spacing: lateral distance between robots [m]; by default 3.5 x the first robot's
            nominal base height (at least 0.8 m).
        meshcat: a Meshcat to draw into (a fresh one bound to localhost by default).

    Returns:
        The page (``Meshcat.StaticHtml()`` with a legend and the follow script).

    Raises:
        ValueError: no track, a track without a logged true state, or a bad ``fps``.
    """
    _check_tracks(tracks, fps)
    if meshcat is None:
        with _quiet_drake_info():
            meshcat = Meshcat(MeshcatParams(host="localhost"))
    scenes = [_add_track(meshcat, tr, first=i == 0, ghost=ghost) for i, tr in enumerate(tracks)]
    model0 = scenes[0].robot.model
    if spacing is None:
        spacing = max(0.8, 3.5 * model0.nominal_base_height)
    offsets = track_offsets(len(tracks), spacing)
    for i, scene in enumerate(scenes):
        _place_track(meshcat, scene, i, offsets[i], model0, forces=forces)
    meshcat.SetObject(FOLLOW_PATH, Sphere(1e-3), Rgba(0.0, 0.0, 0.0, 0.0))
    _aim_camera(meshcat, scenes, model0, spacing)

    t_end = max(float(s.t[-1]) for s in scenes)
    times = np.arange(0.0, t_end + 0.5 / fps, 1.0 / fps)
    meshcat.StartRecording(fps, False)
    for scene, offset in zip(scenes, offsets):
        _record_track(meshcat, scene, times, offset, model0, forces=forces)
    _record_follow_marker(meshcat, scenes, times, model0.state_layout)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    page = meshcat.StaticHtml()
    ghosts = [s.ghost for s in scenes]
    extra = _page_additions([s.label for s in scenes], follow=follow, forces=forces,
                            ghost=any(g is not None for g in ghosts),
                            translucent={g.path: _GHOST_OPACITY for g in ghosts if g})
    return page.replace("</body>", extra + "\n</body>", 1) if "</body>" in page \
        else page + extra


def replay_tracks(runs: Mapping[str, object]) -> list[ReplayTrack]:
    """:class:`ReplayTrack` of each controller's run (``runner.ControllerRun``)."""
    return [ReplayTrack(c, r.scenario, r.result.logs) for c, r in runs.items()]
