"""``qmpc compare``'s run and its report (``report.md``, ``report.html``, ``results.json``).

:func:`run_compare` runs the comparison's specs (:mod:`drake_qmpc.studies.compare`) through
the sweep engine, summarizes them and writes the report: the method and the budget, the
headline table (each cell's score, mean +- 95 % interval over the seeds, and the verdict of
the paired comparison), a table per condition with every metric, a figure per robot, the
accuracy study's tables and plots (``--accuracy DIR``, from ``qmpc accuracy``), and per
condition, in words, what holds.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib import pyplot as plt

from drake_qmpc.errors import ConfigError
from drake_qmpc.studies import compare as C
from drake_qmpc.studies import perturbations as P
from drake_qmpc.studies.accuracy import table_blocks
from drake_qmpc.studies.engines import engine_width, make_engine
from drake_qmpc.studies.report import to_html, to_markdown
from drake_qmpc.studies.rows import run_sweep
from drake_qmpc.studies.tuning_plan import DOCS_STUDY

#: Where ``qmpc accuracy`` keeps the shipped study.
DOCS_ACCURACY = DOCS_STUDY.parents[1] / "results" / "accuracy"


@dataclass
class CompareConfig:
    """``qmpc compare``'s options."""

    conditions: list[str] = field(default_factory=lambda: list(C.CONDITIONS))
    robots: list[str] = field(default_factory=lambda: list(C.ROBOTS))
    seeds: int = 20
    tuned: str = str(DOCS_STUDY)
    accuracy: str | None = str(DOCS_ACCURACY)
    quick: bool = False

    def validate(self) -> None:
        bad = [c for c in self.conditions if c not in C.CONDITIONS]
        if bad:
            raise ConfigError(f"--conditions: unknown {', '.join(map(repr, bad))}; use "
                              f"{', '.join(C.CONDITIONS)}")
        if not self.robots:
            raise ConfigError("--robots: give at least one robot")
        if not isinstance(self.seeds, int) or self.seeds < 2:
            raise ConfigError(f"--seeds must be >= 2 (a confidence interval needs two), got "
                              f"{self.seeds}")


def run_compare(cfg: CompareConfig, out: Path, *, engine: str = "local", jobs: int = 2,
                address: str | None = None, progress=None) -> dict:
    """Run (or resume) the comparison and write its report; returns results.json's
    content."""
    cfg.validate()
    specs = C.make_specs(cfg.conditions, cfg.robots, cfg.seeds, tuned=cfg.tuned,
                         quick=cfg.quick)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"cannot create --out {out}: {err.strerror}") from err
    executor = make_engine(engine, jobs=jobs, address=address)
    started = time.perf_counter()
    try:
        rows = run_sweep(specs, out, row=C.run_spec, columns=C.COLUMNS, executor=executor,
                         progress=progress)
        width = engine_width(executor, jobs)
    finally:
        executor.shutdown()
    ids = {s["run_id"] for s in specs}
    rows = [r for r in rows if r["run_id"] in ids]
    crashed = [r for r in rows if r.get("error")]
    summary = C.summarize(rows, cfg.conditions, cfg.robots)
    result = {"config": cfg.__dict__, "summary": summary, "runs": len(rows),
              "crashed": len(crashed), "session_wall_s": round(time.perf_counter() - started, 1),
              "run_wall_s_total": round(sum(float(r["wall_time_s"] or 0) for r in rows), 1),
              "workers": width, "tuning": _tuning_budget(cfg)}
    (out / "results.json").write_text(json.dumps(_finite(result), indent=1))
    figures = [_figure(summary, robot, cfg, out) for robot in cfg.robots]
    blocks = report_blocks(result, cfg, figures)
    (out / "report.md").write_text(to_markdown(blocks, out))
    (out / "report.html").write_text(to_html(blocks, "drake_qmpc: the comparison"))
    return result


def _finite(x):
    """``x`` with every NaN as None (JSON has no NaN)."""
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _tuning_budget(cfg: CompareConfig) -> dict | None:
    path = Path(cfg.tuned) / "tuned.json" if cfg.tuned != "none" else None
    return json.loads(path.read_text()) if path and path.is_file() else None


def _fmt(ci: dict, digits: int = 3) -> str:
    if not ci or not ci.get("n"):
        return "-"
    if not math.isfinite(ci["lo"]):
        return f"{ci['mean']:.{digits}g}"
    return f"{ci['mean']:.{digits}g} +- {(ci['hi'] - ci['lo']) / 2:.2g}"


def _verdict(c: dict | None) -> str:
    if c is None or not c["n"]:
        return "-"
    rel = c["relative"]
    pct = f"{100 * rel:+.0f} %" if math.isfinite(rel) else "n/a"
    return f"{c['verdict']} ({pct}, p {c['p_t']:.2g})"


def report_blocks(result: dict, cfg: CompareConfig, figures: list[Path]) -> list[tuple]:
    """The report's content (:mod:`drake_qmpc.studies.report` blocks)."""
    s = result["summary"]
    ref, others = s["reference"], [v for v in s["variants"] if v != s["reference"]]
    comp = {(c["condition"], c["robot"], c["metric"], c["other"]): c for c in s["comparisons"]}
    blocks: list[tuple] = [("h1", "The comparison: proposed, convex and mit"),
                           ("p", _method(result, cfg))]
    blocks += _budget_blocks(result)
    header = ["condition", "robot", *(f"{v} score" for v in s["variants"]),
              *(f"{ref} vs {o}" for o in others)]
    rows = []
    for name in cfg.conditions:
        for robot in cfg.robots:
            cell = s["cells"][name][robot]
            rows.append([name, robot, *(_fmt(cell[v]["score"]) + _falls(cell[v])
                                        for v in s["variants"]),
                         *(_verdict(comp.get((name, robot, "score", o))) for o in others)])
    blocks += [("h2", "Headline"),
               ("p", (f"Score: the condition's figure of merit, each error over the paper's "
                     f"value, averaged (lower is better; a fall scores 100 or more). Mean "
                     f"+- half the 95 % interval over {cfg.seeds} seeds; the verdict is the "
                     f"paired difference of {ref} against the other, relative to the other's "
                     f"mean, significant after Holm over all {len(s['comparisons'])} "
                     f"comparisons of the report, else a tie.")),
               ("table", header, rows)]
    blocks += [("img", str(f), f"{f.stem}: score per condition, mean and 95 % interval")
               for f in figures]
    blocks += [("h2", "What holds"), *[("p", line) for line in _findings(s, cfg, comp)]]
    blocks.append(("h2", "Per condition"))
    for name in cfg.conditions:
        cond = C.CONDITIONS[name]
        rows = []
        for robot in cfg.robots:
            cell = s["cells"][name][robot]
            for m in C.metrics_of(cond):
                rows.append([robot, m, *(_fmt(cell[v][m]) for v in s["variants"]),
                             *(_verdict(comp.get((name, robot, m, o))) for o in others)])
        blocks += [("h3", name),
                   ("p", (f"Scenario `{cond.scenario}`, tuned set of `{cond.tuned_on}`, "
                         f"latency {1e3 * cond.latency[0]:.0f} ms sensing + "
                         f"{1e3 * cond.latency[1]:.0f} ms actuation; errors [m, rad] of the "
                         f"true state, falls left out.")),
                   ("table", ["robot", "metric", *s["variants"],
                              *(f"{ref} vs {o}" for o in others)], rows)]
    blocks += _accuracy_blocks(cfg)
    return blocks


def _falls(cell: dict) -> str:
    return f" ({cell['falls']}/{cell['runs']} fell)" if cell["falls"] else ""


def _method(result: dict, cfg: CompareConfig) -> str:
    tuned = ("each variant with its own tuned set (`qmpc tune-all`, in "
             f"`{cfg.tuned}`)" if cfg.tuned != "none" else
             "each variant with the scenario's own weights (`--tuned none`: untuned)")
    return (f"Method: {result['runs']} runs ({result['crashed']} crashed), {cfg.seeds} seeds "
            f"per cell, {tuned}. Seed s is the same perturbation for every variant (paired): "
            f"estimator noise, a {P.PUSH_PER_KG} N s/kg push over 0.1 s at a random time and "
            f"heading, the ground's friction in {P.FRICTION}, and an unknown payload of up to "
            f"{100 * P.PAYLOAD_SHARE:.0f} % of the robot's mass; the tuning drew the same "
            f"kinds on other seeds. Wall time {result['session_wall_s']:.0f} s this session on "
            f"{result['workers']} worker(s) ({result['run_wall_s_total']:.0f} s of runs in all)"
            + (f". Quick mode: {C.QUICK_DURATION:g} s runs, not the experiments." if cfg.quick
               else "."))


def _budget_blocks(result: dict) -> list[tuple]:
    budget = result.get("tuning")
    if not budget:
        return [("p", "Tuning budget: none recorded (no `tuned.json` with the tuned sets).")]
    rows = []
    for robot, cells in budget["robots"].items():
        for exp, cell in cells.items():
            for v, x in cell["variants"].items():
                moved = x.get("last_third_improvement")
                rows.append([robot, exp, v, cell["budget_trials"], x["seeds"],
                             f"{x['best_value']:.3g}",
                             "-" if moved is None else f"{100 * moved:.1f} %",
                             f"{(x.get('wall_s_total') or 0) / 3600:.2f} h"])
    return [("h2", "Tuning budget"),
            ("p", ("Each study: Optuna TPE (seeded, the same for every variant), started from "
                  "MIT's proportions for all; its objective the mean over the seeds of the "
                  "experiment's score. Moved: how much the best value still improved over the "
                  "last third of the trials.")),
            ("table", ["robot", "experiment", "variant", "trials", "seeds", "best", "moved",
                       "wall"], rows)]


def _findings(s: dict, cfg: CompareConfig, comp: dict) -> list[str]:
    ref = s["reference"]
    lines = []
    for name in cfg.conditions:
        for robot in cfg.robots:
            parts = []
            for other in (v for v in s["variants"] if v != ref):
                c = comp.get((name, robot, "score", other))
                if c is None or not c["n"]:
                    parts.append(f"no paired runs against {other}")
                    continue
                rel = abs(c["relative"]) * 100 if math.isfinite(c["relative"]) else math.nan
                if c["verdict"] == "better":
                    parts.append(f"leads {other} by {rel:.0f} % (p {c['p_t']:.2g})")
                elif c["verdict"] == "worse":
                    parts.append(f"loses to {other} by {rel:.0f} % (p {c['p_t']:.2g})")
                else:
                    parts.append(f"ties with {other} (difference {c['diff_mean']:+.3g}, "
                                 f"95 % interval [{c['diff_lo']:.3g}, {c['diff_hi']:.3g}])")
            falls = {v: s["cells"][name][robot][v]["falls"] for v in s["variants"]}
            fell = ", ".join(f"{v} fell {n} times" for v, n in falls.items() if n)
            lines.append(f"**{name}, {robot}**: {ref} " + "; ".join(parts)
                         + (f". Falls: {fell}." if fell else "."))
    return lines


def _accuracy_blocks(cfg: CompareConfig) -> list[tuple]:
    if not cfg.accuracy:
        return []
    folder = Path(cfg.accuracy)
    path = folder / "accuracy.json"
    if not path.is_file():
        return [("h2", "Prediction accuracy"),
                ("p", f"No accuracy study in `{folder}` (run `qmpc accuracy --out {folder}`).")]
    result = json.loads(path.read_text())
    blocks = [("h2", "Prediction accuracy"),
              ("p", ("Each linearization's prediction against the nonlinear rigid body (RK4, "
                    "exact rotation) under the same forces (`qmpc accuracy`)."))]
    blocks += table_blocks(result)
    for robot in result["robots"]:
        for kind in ("sweeps", "horizon"):
            png = folder / f"{robot}_{kind}.png"
            if png.is_file():
                blocks.append(("img", str(png), f"{robot}: prediction error ({kind})"))
    return blocks


def _figure(summary: dict, robot: str, cfg: CompareConfig, out: Path) -> Path:
    matplotlib.use("Agg")
    variants = summary["variants"]
    names = cfg.conditions
    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(names) + 2), 4.2))
    width = 0.8 / len(variants)
    for i, v in enumerate(variants):
        cells = [summary["cells"][n][robot][v]["score"] for n in names]
        mean = np.array([c["mean"] for c in cells])
        err = np.array([[c["mean"] - c["lo"], c["hi"] - c["mean"]] if math.isfinite(c["lo"])
                        else [0.0, 0.0] for c in cells]).T
        ax.bar(np.arange(len(names)) + (i - (len(variants) - 1) / 2) * width, mean, width,
               yerr=err, capsize=3, label=v)
    ax.set_xticks(np.arange(len(names)), names, rotation=30, ha="right", fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("score (lower is better)")
    sets = "tuned set" if cfg.tuned != "none" else "scenario's weights (untuned)"
    ax.set_title(f"{robot}: each variant's {sets} over {cfg.seeds} seeds")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = out / f"compare_{robot}.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path

