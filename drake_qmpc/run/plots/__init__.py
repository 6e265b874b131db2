"""Plots of a run, in the style of the paper's Figs. 4-7, and the plots a researcher reads
first.

Every plot takes the logs of one or more controllers (``{controller: logs}``, each ``logs``
as :class:`drake_qmpc.simulate.SimulationResult` holds them: name -> ``{"t": (N,), "x": (N,
n)}``) and writes one PNG; :func:`write_plots` writes them all. By figure family:

- :mod:`~drake_qmpc.run.plots.tracking`: the paper's Figs. 4-7 (x, y, yaw; position;
  attitude; the x-y plane) and the tracking error of each axis (both controllers on the
  same axes, where a 3x difference shows);
- :mod:`~drake_qmpc.run.plots.gait`: the gait diagram (planned stance against the measured
  contact, per leg);
- :mod:`~drake_qmpc.run.plots.velocity`: commanded against actual velocity in the heading
  frame;
- :mod:`~drake_qmpc.run.plots.forces`: the measured contact forces beside the planned ones
  with the MPC's bounds;
- :mod:`~drake_qmpc.run.plots.solver`: the solve times;
- :mod:`~drake_qmpc.run.plots.estimation`: the state estimate against the truth, one run at
  a time;
- :mod:`~drake_qmpc.run.plots.terrain`: the ground under the path (uneven terrain only);
- :mod:`~drake_qmpc.run.plots.common`: colors, line styles, the figure and its file. Every
  plot against time shades the push windows and names a fall in its legend.

Matplotlib is used through :class:`matplotlib.figure.Figure` and the Agg canvas only (no
``pyplot``), so importing this package changes no global backend and leaks no figures.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from drake_qmpc.core.terrain import TerrainMap
from drake_qmpc.run.logs import Logs
from drake_qmpc.run.plot_files import PLOT_FILES
from drake_qmpc.run.plots.common import PushWindows, pushes_to_draw
from drake_qmpc.run.plots.forces import ForceBounds, plot_contact_forces
from drake_qmpc.run.plots.gait import plot_gait
from drake_qmpc.run.plots.solver import plot_solve_times
from drake_qmpc.run.plots.tracking import (
    plot_attitude,
    plot_position,
    plot_tracking_errors,
    plot_x_y_yaw,
    plot_xy_plane,
    travels_in_plane,
)
from drake_qmpc.run.plots.terrain import plot_terrain_profile
from drake_qmpc.run.plots.velocity import plot_velocity

__all__ = ["write_plots"]



def write_plots(
    runs: Mapping[str, Logs],
    folder: Path,
    *,
    scenario: str,
    fall_times: Mapping[str, float | None] | None = None,
    pushes: PushWindows | None = None,
    bounds: Mapping[str, ForceBounds] | None = None,
    terrain: TerrainMap | None = None,
) -> list[Path]:
    """Write every plot of the run(s) into ``folder``.

    The x-y plane (Fig. 7) is drawn only when the reference travels in both x and y (the
    circle, the straight trot with its turns gives no y motion and is skipped).

    Args:
        runs: controller -> logs; one controller, or several on the same axes.
        folder: existing output folder.
        scenario: scenario name, for the titles.
        fall_times: controller -> fall time [s] or None, marked by a vertical line named in
            the legend.
        pushes: the push windows (start, end) [s] to shade; by default read from the
            ``push_wrench`` log.
        bounds: controller -> the MPC's force bounds, drawn on the contact forces.
        terrain: the ground's map, for the terrain under the path (None or flat: no plot).

    Returns:
        The written files.
    """
    folder = Path(folder)
    label = f"{scenario}: {' vs '.join(runs)}"
    pushes = pushes_to_draw(runs, pushes)
    kw = {"fall_times": fall_times, "pushes": pushes}
    paths = [
        plot_x_y_yaw(runs, folder / PLOT_FILES["x_y_yaw"],
                     title=f"{label} - x, y, yaw (cf. Fig. 4)", **kw),
        plot_position(runs, folder / PLOT_FILES["position"],
                      title=f"{label} - position (cf. Fig. 6)", **kw),
        plot_attitude(runs, folder / PLOT_FILES["attitude"],
                      title=f"{label} - attitude (cf. Figs. 5, 6)", **kw),
        plot_tracking_errors(runs, folder / PLOT_FILES["tracking_error"],
                             title=f"{label} - tracking error (true state - reference)", **kw),
    ]
    if travels_in_plane(runs):
        paths.append(
            plot_xy_plane(
                runs, folder / PLOT_FILES["xy_plane"], title=f"{label} - x-y plane (cf. Fig. 7)"
            )
        )
    paths.append(
        plot_solve_times(
            runs, folder / PLOT_FILES["solve_times"], title=f"{label} - MPC solve times"
        )
    )
    paths.append(plot_contact_forces(
        runs, folder / PLOT_FILES["contact_forces"], bounds=bounds,
        title=f"{label} - contact forces: planned (MPC) and measured (plant)", **kw))
    paths.append(plot_gait(runs, folder / PLOT_FILES["gait"], title=f"{label} - gait diagram",
                           **kw))
    kind = "commanded" if any("command" in lg for lg in runs.values()) else "reference"
    paths.append(plot_velocity(runs, folder / PLOT_FILES["velocity"],
                               title=f"{label} - {kind} against actual velocity "
                                     "(heading frame)", **kw))
    if terrain is not None and not terrain.is_flat:
        paths.append(plot_terrain_profile(runs, terrain, folder / PLOT_FILES["terrain"],
                                          title=f"{label} - the terrain under the path"))
    return paths
