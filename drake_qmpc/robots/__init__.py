"""Robots as data: robot YAMLs (``models/*.yaml``), the plant built from one, the
:class:`~drake_qmpc.core.model.QuadrupedModel` read back from it, and real robots' URDFs
made loadable by Drake.

- :mod:`drake_qmpc.robots.spec`: the robot YAML schema and where robots are found;
- :mod:`drake_qmpc.robots.loading`: ``AddQuadruped`` (URDF, actuators, contact geometry),
  ``QuadrupedModelFromPlant``, ``SetStandingState``;
- :mod:`drake_qmpc.robots.environment`: the plant's options, the ground, a payload;
- :mod:`drake_qmpc.robots.meshes`: visual meshes Drake reads, converted once.

Nothing heavy is imported here: ``drake_qmpc.robots.meshes`` imports trimesh only when a mesh
has to be converted, so importing this package costs nothing without the ``robots`` extra.
"""
