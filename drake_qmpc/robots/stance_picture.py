"""A picture of a robot in its stance with its frames named: the PNG of ``qmpc robot check``.

Three views of what :func:`drake_qmpc.robots.check.CheckRobot` measured, in the base frame
with the ground at the stance: the side (x-z, the left legs' joints named), the front (y-z,
the front legs' joints named) and the top (x-y, every foot frame named). The base's contact
geometry is drawn as boxes, each leg as a line ab/ad joint - hip joint - knee joint - foot
center, the foot spheres as circles.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from drake_qmpc.core.leg_kinematics import LEG_NAMES
from drake_qmpc.errors import ConfigError

__all__ = ["WriteStancePicture"]

#: Each leg's colour (FL, FR, RL, RR).
_COLORS = {"FL": "tab:blue", "FR": "tab:orange", "RL": "tab:green", "RR": "tab:red"}
#: The views: title, the base frame's axes drawn (horizontal, vertical), the legs whose
#: joint names are written.
_VIEWS = (("side (x forward, z up; left legs named)", (0, 2), ("FL", "RL")),
          ("front (y left, z up; front legs named)", (1, 2), ("FL", "FR")),
          ("top (x forward, y left; feet named)", (0, 1), ()))


def WriteStancePicture(check, path: str | Path) -> Path:
    """Draw the stance of ``check`` (a :class:`~drake_qmpc.robots.check.RobotCheck`) into the
    PNG ``path`` (its folder is made).

    Returns:
        The path written.

    Raises:
        ConfigError: the folder cannot be made or the file written.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"cannot write {path}: {err.strerror or err}") from None
    fig = Figure(figsize=(18, 5.2), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 3, width_ratios=[1.25, 1.0, 1.25])
    ground = -check.stance_height
    for ax, (title, (h, v), named) in zip(axes, _VIEWS):
        _draw_view(ax, check, h, v, named, ground if v == 2 else None)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(f"{'xyz'[h]} in the base frame [m]")
        ax.set_ylabel(f"{'xyz'[v]} in the base frame [m]")
        ax.set_aspect("equal")
        ax.grid(True, alpha=0.3)
    levels = [f.level for f in check.findings]
    fig.suptitle(
        f"{check.robot} in its stance: base origin {check.stance_height:.3f} m above the "
        f"ground, foot spheres r {check.foot_radius:.3f} m; checks: "
        f"{levels.count('ERROR')} errors, {levels.count('WARNING')} warnings", fontsize=12)
    try:
        fig.savefig(path)
    except OSError as err:
        raise ConfigError(f"cannot write {path}: {err.strerror or err}") from None
    return path


def _draw_view(ax, check, h: int, v: int, named: tuple[str, ...], ground: float | None) -> None:
    """One view: boxes, legs, feet, names; the ground line when z is drawn."""
    points = [np.zeros(3)]
    for lo, hi in check.base_boxes:
        lo, hi = np.array(lo), np.array(hi)
        ax.add_patch(Rectangle((lo[h], lo[v]), hi[h] - lo[h], hi[v] - lo[v], facecolor="0.85",
                               edgecolor="0.3", lw=1.2, zorder=1))
        points += [lo, hi]
    ax.plot([0], [0], marker="+", color="k", ms=12, zorder=5)
    ax.annotate("base frame", (0, 0), xytext=(0, -14), textcoords="offset points", fontsize=8,
                ha="center")
    # Legs drawn far side first, so that the named (near) legs are on top.
    for leg in sorted(LEG_NAMES, key=lambda name: name in named):
        frames = check.legs[leg]
        p = np.array([xyz for _, xyz in frames])
        points += list(p)
        color = _COLORS[leg]
        ax.plot(p[:, h], p[:, v], "-o", color=color, lw=2.5, ms=5, zorder=3,
                alpha=1.0 if (not named or leg in named) else 0.45, label=leg)
        ax.add_patch(Circle((p[-1, h], p[-1, v]), check.foot_radius, facecolor=color,
                            edgecolor="k", alpha=0.5, zorder=2))
        if leg in named:
            _name_frames(ax, frames, h, v, color)
        elif not named:
            name, xyz = frames[-1]  # outward, clear of the foot's circle
            ax.annotate(f"{leg}: {name}", (xyz[h], xyz[v]), xytext=(0, 12 if xyz[v] > 0 else -20),
                        textcoords="offset points", fontsize=8, color=color, ha="center")
    points = np.array(points)
    span = np.ptp(points, axis=0)
    margin = 0.15 * float(max(span[h], span[v], 0.1))
    lo, hi = points.min(axis=0) - margin, points.max(axis=0) + margin
    if ground is not None:
        lo[v] = min(lo[v], ground - margin)
        ax.axhline(ground, color="saddlebrown", lw=2)
        ax.annotate("ground", (lo[h], ground), xytext=(4, -12), textcoords="offset points",
                    fontsize=8, color="saddlebrown")
    # Room on either side for the names.
    ax.set_xlim(lo[h] - 1.5 * margin, hi[h] + 1.5 * margin)
    ax.set_ylim(lo[v], hi[v])
    handles, labels = ax.get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda i: LEG_NAMES.index(labels[i]))
    ax.legend([handles[i] for i in order], [labels[i] for i in order], loc="upper right",
              fontsize=8)


#: Where a frame's name goes from its point (offset points), by its place in the leg: the
#: ab/ad joint above, the hip joint below, the knee and the foot beside.
_OFFSETS = ((0, 9), (0, -15), (9, -3), (10, 6))


def _name_frames(ax, frames, h: int, v: int, color: str) -> None:
    """Write a leg's frame names beside its points; frames drawn at the same place share
    one label ("FL_hip_abad / FL_hip_pitch")."""
    groups: dict[tuple, list[tuple[int, str, tuple]]] = {}
    for k, (name, xyz) in enumerate(frames):
        key = (round(xyz[h] / 0.005), round(xyz[v] / 0.005))
        groups.setdefault(key, []).append((k, name, xyz))
    for members in groups.values():
        k, _, xyz = members[0]
        # Names go outward: away from the base frame's origin along the horizontal axis.
        side = -1 if xyz[h] < 0 else 1
        dx, dy = _OFFSETS[k]
        ax.annotate(" / ".join(name for _, name, _ in members), (xyz[h], xyz[v]),
                    xytext=(side * dx, dy), textcoords="offset points", fontsize=8,
                    color=color, zorder=6,
                    ha="center" if dx == 0 else ("left" if side > 0 else "right"))
