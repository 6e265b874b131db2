"""The shipped robots: one YAML per robot and the paper's robot's URDF (``quadruped.urdf``).

Installed as the package data ``drake_qmpc.models`` (``pyproject.toml`` maps this folder to
it), so that ``drake_qmpc.robots.spec.models_dir`` finds them through ``importlib.resources``
in an editable install and in a wheel alike. This file holds no code.
"""
