"""The robustness card of a robot and a controller (``qmpc robustness``): a standard battery
of disturbances, each the threshold the robot survives, found by bisection.

Conditions (each over ``seeds`` seeds of estimator noise, so a threshold has a spread):

- **pushes**, 0.1 s at the base, in ``directions`` directions (every 360/n deg; 0 forward,
  90 to the left), standing (with push recovery by stepping: ``stand_push_recovery``) and
  trotting in place at ``phases`` phases of the gait cycle: the largest impulse survived
  [N s], and per kg of the robot's mass;
- an unknown **payload** on the base, as a share of the robot's mass [%];
- the ground's **friction** coefficient (the lowest survived);
- **latency**, sensing and actuation alike [ms];
- **weak motors**: each motor's strength, a share of its effort limit (the lowest);
- **sensor noise**, a multiple of the nominal levels;
- **a motor cut**: each motor's torque cut to zero for 0.2 s while trotting (survived or not).

A threshold's bisection runs over a severity s in [0, 1] (the condition's value an affine
function of s): the run at s = 1 first (survived: the threshold is at least the range's
end), then ``iterations`` halvings, each round of every bisection run at once on the
engine. A run is a pure function of its spec and is keyed by its hash in ``runs.csv``, so a
card resumes where it stopped and a bisection's path is the same on a resume.
"""

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from drake_qmpc.core.disturbances import MotorCut, Push
from drake_qmpc.core.gait import GAIT_TABLE
from drake_qmpc.core.sensors import LatencyConfig
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.environment import Payload
from drake_qmpc.scenario import CONTROLLERS, load_scenario
from drake_qmpc.studies.report import to_html, to_markdown
from drake_qmpc.studies.rows import RunPlan, run_id, run_row, run_sweep, sensor_noise

COLUMNS = ("run_id", "robot", "controller", "mode", "condition", "direction_deg", "phase",
           "seed", "severity", "value", "fell", "fall_time_s", "wall_time_s", "error")
MODES = {"standing": "stand_push_recovery", "trotting": "trot_in_place"}
#: The trot's period [s] and its start in trot_in_place [s] (the phases are of its cycle).
TROT_START = 0.5
#: Nominal estimator noise (position [m], orientation [rad], angular velocity [rad/s],
#: linear velocity [m/s]); the noise condition scales it.
NOISE = (0.002, 0.005, 0.05, 0.02)
#: Each condition: (mode, unit, value at severity 0, value at severity 1).
RANGES = {
    "payload": ("trotting", "% of mass", 0.0, 100.0),
    "friction": ("trotting", "mu", 1.0, 0.05),
    "latency": ("trotting", "ms", 0.0, 20.0),
    "motor_strength": ("trotting", "share of the limit", 1.0, 0.05),
    "noise": ("trotting", "x nominal", 0.0, 32.0),
}


@dataclass
class CardConfig:
    """What the card measures."""

    robot: str = "table1"
    controller: str = "proposed"
    seeds: int = 2
    directions: int = 8
    phases: int = 4
    iterations: int = 4
    # The largest push tried [N s per kg of the robot's mass].
    max_push_per_kg: float = 4.0
    duration: float = 3.5
    push_start: float = 1.2
    cut_s: float = 0.2
    # The conditions besides the pushes (names of RANGES) and the joints cut (0-11).
    conditions: tuple[str, ...] = tuple(RANGES)
    cut_joints: tuple[int, ...] = tuple(range(12))

    def validate(self) -> None:
        if self.controller not in CONTROLLERS:
            raise ConfigError(f"--controller: unknown {self.controller!r}; use "
                              f"{', '.join(CONTROLLERS)}")
        for name in ("seeds", "directions", "phases", "iterations"):
            if not (isinstance(getattr(self, name), int) and getattr(self, name) >= 1):
                raise ConfigError(f"--{name} must be an integer >= 1, got {getattr(self, name)}")
        if not (self.max_push_per_kg > 0 and self.duration > self.push_start + 0.8):
            raise ConfigError("max_push_per_kg must be > 0 and the runs outlast push_start "
                              "by 0.8 s")
        for c in self.conditions:
            if c not in RANGES:
                raise ConfigError(f"unknown condition {c!r}; use {', '.join(RANGES)}")
        for j in self.cut_joints:
            if not 0 <= j < 12:
                raise ConfigError(f"cut joints are 0..11, got {j}")


def _mass(robot: str) -> float:
    """The robot's mass [kg] (the plant's)."""
    qd = MakeQuadrupedDiagram(load_scenario("stand", robot=robot), log_measured_forces=False)
    return float(qd.model.mass)


def value_of(condition: str, severity: float, max_push: float) -> float:
    """A condition's value at a severity in [0, 1]."""
    if condition == "push":
        return max_push * severity
    _, _, v0, v1 = RANGES[condition]
    return v0 + (v1 - v0) * severity


def _spec(cfg: CardConfig, mode: str, condition: str, seed: int, severity: float, *,
          mass: float, direction: float = 0.0, phase: float = 0.0,
          joint: int | None = None) -> dict:
    spec = {"robot": cfg.robot, "controller": cfg.controller, "mode": mode,
            "condition": condition, "direction_deg": direction, "phase": phase,
            "seed": seed, "severity": round(float(severity), 6), "mass_kg": mass,
            "max_push_Ns": cfg.max_push_per_kg * mass, "duration_s": cfg.duration,
            "push_start_s": cfg.push_start, "cut_s": cfg.cut_s}
    spec["value"] = float(joint) if condition == "motor_cut" else \
        round(value_of(condition, severity, spec["max_push_Ns"]), 6)
    spec["run_id"] = run_id(spec)
    return spec


def perturbed(sc, spec: dict):
    """``sc`` under a card run's disturbance (its seed's estimator noise always)."""
    changes = {"pushes": [], "sensor_noise": sensor_noise(NOISE, int(spec["seed"]))}
    c, v = spec["condition"], float(spec["value"])
    if c == "push":
        start = spec["push_start_s"]
        if spec["mode"] == "trotting":  # at the phase of the cycle under way at start
            period = GAIT_TABLE["trot"].period
            cycles = math.floor((start - TROT_START) / period)
            start = TROT_START + (cycles + float(spec["phase"])) * period
        a = math.radians(float(spec["direction_deg"]))
        force = [v / 0.1 * math.cos(a), v / 0.1 * math.sin(a), 0.0]
        changes["pushes"] = [Push(start=start, duration=0.1, force=force)] if v > 0 else []
    elif c == "payload":
        changes["payload"] = Payload(mass=v / 100.0 * float(spec["mass_kg"]),
                                     offset=[0.0, 0.0, 0.08])
    elif c == "friction":
        changes["terrain"] = dataclasses.replace(sc.terrain, friction=v)
    elif c == "latency":
        step = sc.plant.multibody.time_step
        d = round(v / 1000.0 / step) * step
        changes["latency"] = LatencyConfig(sensing=d, actuation=d)
    elif c == "motor_strength":
        changes["faults"] = dataclasses.replace(sc.faults, motor_strength=v)
    elif c == "noise":
        levels = [v * n for n in NOISE]
        changes["sensor_noise"] = sensor_noise(levels, int(spec["seed"]))
    elif c == "motor_cut":
        t0 = float(spec["push_start_s"])
        changes["faults"] = dataclasses.replace(sc.faults, motor_cuts=[
            MotorCut(joint=int(spec["value"]), start=t0, end=t0 + float(spec["cut_s"]))])
    return dataclasses.replace(sc, **changes)


def plan_of(spec: dict) -> RunPlan:
    return RunPlan(scenario=MODES[spec["mode"]], controller=spec["controller"],
                   robot=spec["robot"], duration=float(spec["duration_s"]),
                   perturb=lambda sc: perturbed(sc, spec))


def run_spec(spec: dict) -> dict:
    """One card run's row (never raises)."""
    row = {k: spec.get(k, "") for k in COLUMNS}
    row["robot"] = Path(str(spec["robot"])).stem
    run = run_row(spec, plan_of)
    row.update({k: run.get(k, "") for k in ("fell", "fall_time_s", "error")})
    row["wall_time_s"] = round(run["wall_time_s"], 3)
    return row


def _bisections(cfg: CardConfig, mass: float) -> list[tuple]:
    """Every bisection: (key, make_spec(severity))."""
    out = []
    for seed in range(cfg.seeds):
        for mode in MODES:
            phases = [k / cfg.phases for k in range(cfg.phases)] if mode == "trotting" else [0.0]
            for d in range(cfg.directions):
                for phase in phases:
                    angle = round(360.0 * d / cfg.directions, 3)
                    out.append(((mode, "push", angle, phase, seed), lambda s, m=mode, a=angle,
                                p=phase, sd=seed: _spec(cfg, m, "push", sd, s, mass=mass,
                                                        direction=a, phase=p)))
        for condition in cfg.conditions:
            mode = RANGES[condition][0]
            out.append(((mode, condition, 0.0, 0.0, seed),
                        lambda s, c=condition, m=mode, sd=seed: _spec(cfg, m, c, sd, s,
                                                                      mass=mass)))
    return out


def run_card(cfg: CardConfig, out: Path, *, executor=None, jobs: int = 2,
             progress=None) -> dict:
    """Run (or resume) the card into ``out``: runs.csv, card.json, card.md, card.html."""
    cfg.validate()
    mass = _mass(cfg.robot)
    bis = _bisections(cfg, mass)
    state = {key: [0.0, 1.0, None] for key, _ in bis}  # lo (survived), hi, done
    rows: dict[str, dict] = {}

    def run(specs):
        for r in run_sweep(specs, out, row=run_spec, columns=COLUMNS, executor=executor,
                           jobs=jobs, progress=progress):
            rows[r["run_id"]] = r

    def fell(spec) -> bool | None:
        r = rows.get(spec["run_id"])
        if r is None or r.get("error"):
            return None
        return str(r["fell"]).lower() == "true"

    # Round 0: every bisection at severity 1; then halvings.
    first = {key: make(1.0) for key, make in bis}
    run(list(first.values()))
    for key, spec in first.items():
        f = fell(spec)
        if f is False:
            state[key] = [1.0, 1.0, True]  # survived the range's end
        elif f is None:
            state[key][2] = "error"
    for _ in range(cfg.iterations):
        todo = {key: make(0.5 * (state[key][0] + state[key][1]))
                for key, make in bis if state[key][2] is None}
        if not todo:
            break
        run(list(todo.values()))
        for key, spec in todo.items():
            f = fell(spec)
            mid = 0.5 * (state[key][0] + state[key][1])
            if f is None:
                state[key][2] = "error"
            elif f:
                state[key][1] = mid
            else:
                state[key][0] = mid
    cuts = [_spec(cfg, "trotting", "motor_cut", seed, 0.0, mass=mass, joint=j)
            for seed in range(cfg.seeds) for j in cfg.cut_joints]
    run(cuts)
    card = summarize(cfg, mass, state, {s["run_id"]: fell(s) for s in cuts}, cuts)
    crashed = sum(1 for r in rows.values() if r.get("error"))
    card["runs"], card["crashed"] = len(rows), crashed
    (out / "card.json").write_text(json.dumps(card, indent=1) + "\n")
    write_card(card, out)
    return card


def summarize(cfg: CardConfig, mass: float, state: dict, cut_fell: dict, cuts) -> dict:
    """The thresholds per condition over the seeds (mean, min, max)."""
    max_push = cfg.max_push_per_kg * mass

    def stats(values):
        v = np.asarray(values, dtype=float)
        return {"mean": float(v.mean()), "min": float(v.min()), "max": float(v.max())} \
            if v.size else None

    pushes = {}
    for (mode, condition, angle, phase, _), (lo, _, done) in state.items():
        if condition != "push" or done == "error":
            continue
        pushes.setdefault(mode, {}).setdefault(str(angle), {}).setdefault(
            str(phase), []).append(lo * max_push)
    push_card = {mode: {angle: {"by_phase": {p: stats(v) for p, v in ph.items()},
                                "worst_phase": stats([min(v[i] for v in ph.values())
                                                      for i in range(cfg.seeds)
                                                      if all(len(v) > i for v in ph.values())])}
                        for angle, ph in angles.items()}
                 for mode, angles in pushes.items()}
    others = {}
    for (_, condition, _, _, _), (lo, _, done) in state.items():
        if condition == "push" or done == "error":
            continue
        others.setdefault(condition, []).append(value_of(condition, lo, max_push))
    at_end = {(m, c) for (m, c, *_), (lo, _, d) in state.items() if d is True}
    return {"robot": cfg.robot, "controller": cfg.controller, "mass_kg": mass,
            "max_push_Ns": max_push,
            "config": {k: list(v) if isinstance(v, tuple) else v
                       for k, v in dataclasses.asdict(cfg).items()},
            "pushes": push_card,
            "conditions": {c: {"unit": RANGES[c][1], **(stats(v) or {}),
                               "range": [RANGES[c][2], RANGES[c][3]],
                               "range_end_survived": any(k == c for _, k in at_end)}
                           for c, v in others.items()},
            "motor_cut": {str(int(s["value"])): cut_fell.get(s["run_id"]) for s in cuts
                          if s["seed"] == 0},
            "resolution": 1.0 / 2 ** cfg.iterations}


def write_card(card: dict, out: Path) -> None:
    """card.md and card.html (tables, the polar plot of the push thresholds, the method)."""
    figure = out / "pushes.png"
    _polar(card, figure)
    mass, res = card["mass_kg"], card["resolution"] * card["max_push_Ns"]
    blocks = [("h1", f"Robustness card: {card['robot']}, {card['controller']}"),
              ("p", f"{card['runs']} runs, {card['crashed']} crashed. Mass {mass:.2f} kg; "
                    f"pushes up to {card['max_push_Ns']:.1f} N s "
                    f"({card['config']['max_push_per_kg']:g} N s/kg), bisection to "
                    f"{res:.2f} N s; {card['config']['seeds']} seeds of estimator noise."),
              ("img", figure, "largest push survived by direction (worst phase, trotting)")]
    for mode, angles in card["pushes"].items():
        rows = []
        for angle, cell in sorted(angles.items(), key=lambda kv: float(kv[0])):
            w = cell["worst_phase"]
            rows.append([angle, f"{w['mean']:.1f}", f"{w['min']:.1f}-{w['max']:.1f}",
                         f"{w['mean'] / mass:.2f}"]
                        + [f"{cell['by_phase'][p]['mean']:.1f}" for p in sorted(cell["by_phase"])])
        phases = sorted(next(iter(angles.values()))["by_phase"])
        blocks += [("h2", f"Pushes, {mode}"),
                   ("table", ["direction [deg]", "threshold [N s]", "over seeds", "[N s/kg]"]
                    + [f"phase {p}" for p in phases], rows)]
    rows = [[c, v["unit"], f"{v['mean']:.3g}", f"{v['min']:.3g}-{v['max']:.3g}",
             "yes" if v["range_end_survived"] else ""]
            for c, v in card["conditions"].items()]
    blocks += [("h2", "Other conditions (trotting in place)"),
               ("table", ["condition", "unit", "threshold", "over seeds",
                          "survived the range's end"], rows),
               ("h2", "One motor cut for 0.2 s (trotting)"),
               ("table", ["joint", "survived"],
                [[j, "yes" if f is False else ("no" if f else "error")]
                 for j, f in card["motor_cut"].items()]),
               ("h2", "Method"),
               ("p", "Each threshold is a bisection over the condition's range (`qmpc "
                     "robustness`, drake_qmpc.studies.robustness_card): the run at the "
                     "range's end first, then halvings; a threshold is the most severe "
                     "value survived. Standing is with push recovery by stepping "
                     "(`stand_push_recovery`); trotting is `trot_in_place`, the push at "
                     "the given phase of the trot's cycle. Every run has its seed's "
                     "estimator noise.")]
    (out / "card.md").write_text(to_markdown(blocks, out))
    (out / "card.html").write_text(to_html(blocks, f"Robustness card: {card['robot']}"))


def _polar(card: dict, path: Path) -> None:
    fig = Figure(figsize=(5.5, 5.5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="polar")
    for mode, angles in card["pushes"].items():
        items = sorted(angles.items(), key=lambda kv: float(kv[0]))
        a = [math.radians(float(k)) for k, _ in items]
        r = [c["worst_phase"]["mean"] for _, c in items]
        ax.plot(a + a[:1], r + r[:1], marker="o", label=mode)
    ax.set_title(f"{card['robot']}, {card['controller']}: push survived [N s]")
    ax.legend(loc="lower right", fontsize=8)
    fig.savefig(path, dpi=110)
