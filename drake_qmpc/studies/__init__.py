"""Studies: many runs, each a pure function ``spec -> row``, mapped by an engine.

- :mod:`~drake_qmpc.studies.rows`: the one ``spec -> row`` every study runs (load the
  scenario, set, perturb, build, simulate, score) and a sweep's resumable ``runs.csv``;
- :mod:`~drake_qmpc.studies.engines`: local processes or Ray tasks, one interface;
- :mod:`~drake_qmpc.studies.robustness`: ``qmpc sweep``, the robustness sweep;
- :mod:`~drake_qmpc.studies.grid`: ``qmpc sweep --scenario S --grid ...``, a grid over
  any fields of a scenario file;
- :mod:`~drake_qmpc.studies.tune`: ``qmpc tune``, Optuna over one controller's weights;
- :mod:`~drake_qmpc.studies.bench`: ``qmpc bench``, the timings of the MPC update and of
  the closed loop.
"""
