"""Public entry point of the centroidal prediction: ``from drake_qmpc.centroidal import
prediction_matrices``. The implementation lives in :mod:`drake_qmpc.core.centroidal`."""

from drake_qmpc.core.centroidal import VARIANTS, prediction_matrices, unpack_states

__all__ = ["VARIANTS", "prediction_matrices", "unpack_states"]
