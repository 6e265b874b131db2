"""The terrain under the path: the ground's height under the base's true path, the base's
height above it, and the ground's slope there, against the distance travelled (drawn when
the scenario's terrain is not flat)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from drake_qmpc.core.terrain import TerrainMap
from drake_qmpc.run.logs import Logs, body_pose
from drake_qmpc.run.plots.common import controller_color, line_kwargs, new_figure, save_figure

__all__ = ["plot_terrain_profile"]


def plot_terrain_profile(runs: Mapping[str, Logs], terrain: TerrainMap, path: Path, *,
                         title: str = "") -> Path:
    """The ground under each controller's path (top), the base's height above it (middle)
    and the ground's slope under the base (bottom), against the distance travelled."""
    fig, axes = new_figure(3, height=2.0)
    single = len(runs) == 1
    for controller, logs in runs.items():
        t, p, _ = body_pose(logs, "plant_state")
        if not t.size:
            continue
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p[:, :2], axis=0), axis=1))])
        h, n = terrain.query(p[:, 0], p[:, 1])
        kw = line_kwargs(controller, len(runs), controller_color(controller, single))
        kw.pop("label", None)
        axes[0, 0].fill_between(s, h, h.min() - 0.05, color="0.8", step="mid")
        axes[0, 0].plot(s, h, color="0.4", linewidth=1.0, label=f"ground under {controller}")
        axes[0, 0].plot(s, p[:, 2], label=f"base ({controller})", **kw)
        axes[1, 0].plot(s, p[:, 2] - h, label=controller, **kw)
        axes[2, 0].plot(s, np.degrees(np.arccos(np.clip(n[:, 2], -1.0, 1.0))), label=controller,
                        **kw)
    axes[0, 0].set_ylabel("height [m]")
    axes[1, 0].set_ylabel("base above\nground [m]")
    axes[2, 0].set_ylabel("slope [deg]")
    axes[2, 0].set_xlabel("distance travelled [m]")
    for ax in axes[:, 0]:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)
