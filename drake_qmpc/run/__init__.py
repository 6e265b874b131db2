"""One run of a scenario and its artefacts.

- :mod:`~drake_qmpc.run.runner`: :func:`RunScenario` (simulate, then write everything);
- :mod:`~drake_qmpc.run.logs`: named log columns, the body pose in the logs, ``log.npz``;
- :mod:`~drake_qmpc.run.metrics`: ``metrics.json`` (the one definition of tracking error)
  and its one-screen summary;
- :mod:`~drake_qmpc.run.artifacts`: the staged, atomically committed output folder and the
  file writers;
- :mod:`~drake_qmpc.run.plots`: the PNG plots in the style of the paper's figures, by figure
  family, and the estimate against the truth.
"""

from drake_qmpc.run.artifacts import OutputDirError, StagedDir, default_out_dir
from drake_qmpc.run.logs import log_columns, read_log
from drake_qmpc.run.metrics import (
    format_summary,
    run_metrics,
    solve_stats_from_logs,
    tracking_from_logs,
)
from drake_qmpc.run.runner import (
    CONTROLLER_CHOICES,
    ControllerRun,
    RunOutcome,
    RunScenario,
    controllers_of,
    prepare_scenario,
)

__all__ = [
    "CONTROLLER_CHOICES",
    "ControllerRun",
    "OutputDirError",
    "RunOutcome",
    "RunScenario",
    "StagedDir",
    "controllers_of",
    "default_out_dir",
    "format_summary",
    "log_columns",
    "prepare_scenario",
    "read_log",
    "run_metrics",
    "solve_stats_from_logs",
    "tracking_from_logs",
]
