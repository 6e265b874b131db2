"""drake_qmpc: model-predictive control of quadruped robots in Drake.

Implements the linearized centroidal MPC of Chi, Jiang and Zheng, "A Linearization of
Centroidal Dynamics for the Model-Predictive Control of Quadruped Robots", beside the
MIT convex MPC baseline (the paper's ref. [36]).

Layers point one way: ``core`` (pure numpy) <- ``systems`` (Drake LeafSystems)
<- ``diagram`` <- ``cli``.
"""

__version__ = "0.1.0"
