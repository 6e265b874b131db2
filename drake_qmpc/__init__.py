"""drake_qmpc: model-predictive control of quadruped robots in Drake.

Implements the linearized centroidal MPC of Chi, Jiang and Zheng, "A Linearization of
Centroidal Dynamics for the Model-Predictive Control of Quadruped Robots", beside the
MIT convex MPC baseline (the paper's ref. [36]).

Layers point one way: ``core`` (pure numpy) <- ``systems`` (Drake LeafSystems)
<- ``diagram`` <- ``cli``.
"""

import os as _os

# The MPC's matrices are small (~100 x 100): a multi-threaded BLAS only adds contention
# with the simulator on a 2-core machine (measured: QP assembly 4.6 ms -> 0.5 ms).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")

__version__ = "0.1.0"
