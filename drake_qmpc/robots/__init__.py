"""Real robots: their URDFs made loadable by Drake (meshes), and what builds on them.

Nothing heavy is imported here: ``drake_qmpc.robots.meshes`` imports trimesh only when a mesh
has to be converted, so importing this package costs nothing without the ``robots`` extra.
"""
