"""The shipped scenarios: each YAML file describes one diagram to build and run.

Installed as the package data ``drake_qmpc.scenarios`` (``pyproject.toml`` maps this folder to
it), so that ``drake_qmpc.scenario.scenarios_dir`` finds them through ``importlib.resources``
in an editable install and in a wheel alike. This file holds no code.
"""
