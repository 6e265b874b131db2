"""The centroidal MPC's parameters: the model of Table I, the weights of the QP (30), the
QP backend's options, and each variant's own settings over the shared ones.

In a scenario YAML they are the ``mpc`` section; :meth:`MpcConfig.resolved` gives the
configuration one variant runs with.
"""


import dataclasses
from dataclasses import dataclass, field

import numpy as np

from drake_qmpc.core.centroidal import VARIANTS
from drake_qmpc.core.qp_backends import QpOptions, check_backend
from drake_qmpc.core.variant_settings import (
    apply_variant_settings,
    validate_variant_settings,
    variant_settings_class,
)

#: The longest horizon K a scenario may ask [steps] (the paper's is 10): the condensed QP's
#: matrices grow as K^2 and a solve faster still.
MAX_HORIZON = 100

#: The values of ``MpcConfig.inertia_source`` (drake_qmpc.core.model.INERTIA_SOURCES).
INERTIA_SOURCES = ("table", "composite", "base")


@dataclass
class MpcParams:
    """Parameters of the centroidal MPC (model of Table I, weights of (30), QP options);
    :class:`MpcConfig` adds the per-variant settings."""

    # Linearization: "proposed" (the paper), "convex" (MIT convex MPC, ref. [36], as the
    # paper describes it) or "mit" (MIT Cheetah-Software's code: rpy state, cost on rpy).
    variant: str = "proposed"
    # Prediction horizon K [steps] and step Delta T [s]; 10 x 0.05 s = one 0.5 s gait cycle.
    horizon: int = 10
    dt: float = 0.05
    # Robot mass m [kg] (Table I: 12.4; the diagram sets the plant's total mass).
    mass: float = 12.4
    # Principal moments of inertia (I_x, I_y, I_z) of the base [kg m^2] (Table I).
    inertia: list[float] = field(default_factory=lambda: [0.067, 0.272, 0.324])
    # Where the diagram takes the MPC's inertia from: "table" (`inertia` above, e.g. the
    # paper's Table I), "composite" (the whole robot's composite rigid-body inertia about
    # its CoM in the nominal stance) or "base" (the base body's alone), both from the plant.
    inertia_source: str = "table"
    # Where the MPC puts the centre of mass of (9)-(29), in the base frame [m]: "model"
    # (the whole robot's CoM in the nominal stance, QuadrupedModel.com_B, set by the
    # diagram) or "base_origin" (the base frame's origin, as Table I's massless legs have it).
    com: str = "model"
    # The CoM in the base frame the MPC uses [m] (filled from `com` by the diagram).
    com_B: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Friction coefficient mu of Eq. (5) (Table I).
    mu: float = 0.5
    # Normal-force bounds f^L, f^U of a stance foot [N].
    f_min: float = 1.0
    f_max: float = 160.0
    # Diagonal weights of the state error (31): position [1/m^2], velocity [s^2/m^2],
    # orientation dtheta (mit: roll, pitch, yaw error) [1/rad^2], angular velocity
    # [s^2/rad^2]. MIT's Q (ConvexMPCLocomotion.cpp) is in these units and order.
    w_p: list[float] = field(default_factory=lambda: [40.0, 40.0, 100.0])
    w_pdot: list[float] = field(default_factory=lambda: [2.0, 2.0, 2.0])
    w_theta: list[float] = field(default_factory=lambda: [200.0, 200.0, 100.0])
    w_omega: list[float] = field(default_factory=lambda: [0.5, 0.5, 0.5])
    # Diagonal weight of the contact forces W_f [1/N^2].
    w_f: list[float] = field(default_factory=lambda: [1e-4, 1e-4, 1e-4])
    # QP backend: "osqp" (Drake MathematicalProgram + OsqpSolver), "clarabel" (Drake
    # ClarabelSolver), or from the optional extra [fast]: "daqp", "proxsuite".
    backend: str = "osqp"
    # Backend options (OSQP tolerances and rho rule, active-set refinement, Clarabel
    # tolerance), chosen by `qmpc bench` (docs/performance.md).
    qp: QpOptions = field(default_factory=QpOptions)
    # A returned plan may violate (5) by at most this much [N] before it is rejected.
    constraint_tolerance: float = 0.5

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {self.variant!r}")
        if not (isinstance(self.horizon, (int, float, np.integer)) and
                float(self.horizon).is_integer() and self.horizon >= 1):
            raise ValueError(f"horizon must be a positive integer, got {self.horizon}")
        if self.horizon > MAX_HORIZON:
            raise ValueError(f"horizon must be <= {MAX_HORIZON} steps (the QP's memory grows "
                             f"as K^2), got {self.horizon}")
        for name in ("dt", "mass"):
            val = getattr(self, name)
            if not np.isfinite(val) or val <= 0:
                raise ValueError(f"{name} must be finite and > 0, got {val}")
        inertia = np.asarray(self.inertia, dtype=float)
        if inertia.shape != (3,) or not np.all(np.isfinite(inertia)) or np.any(inertia <= 0):
            raise ValueError(f"inertia must be 3 positive moments, got {self.inertia}")
        if self.com not in ("model", "base_origin"):
            raise ValueError(f"com must be 'model' or 'base_origin', got {self.com!r}")
        c = np.asarray(self.com_B, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ValueError(f"com_B must be 3 finite numbers [m], got {self.com_B}")
        if self.inertia_source not in INERTIA_SOURCES:
            raise ValueError(f"inertia_source must be one of {INERTIA_SOURCES}, got "
                             f"{self.inertia_source!r}")
        if not (self.mu >= 0 and np.isfinite(self.mu)):
            raise ValueError(f"mu must be finite and >= 0, got {self.mu}")
        if not (0.0 <= self.f_min <= self.f_max):
            raise ValueError(f"f_min must be in [0, f_max = {self.f_max}], got {self.f_min}")
        for name in ("w_p", "w_pdot", "w_theta", "w_omega", "w_f"):
            w = np.asarray(getattr(self, name), dtype=float)
            if w.shape != (3,) or not np.all(np.isfinite(w)) or np.any(w < 0):
                raise ValueError(f"{name} must be 3 nonnegative weights, got {getattr(self, name)}")
        if np.min(self.w_f) <= 0:
            raise ValueError(
                f"w_f must be positive (it makes the QP strictly convex), got {self.w_f}")
        check_backend(self.backend)
        try:
            self.qp.validate()
        except ValueError as err:
            raise ValueError(f"qp.{err}") from err

    def state_weights(self) -> np.ndarray:
        """(12,) diagonal of W_k, in the order of x_k = [p, pdot, dtheta, omega]."""
        return np.concatenate([self.w_p, self.w_pdot, self.w_theta, self.w_omega]).astype(float)


#: A partial MpcParams (every field but ``variant`` and ``qp``, None = not set): one
#: variant's own weights, bounds or model settings over the shared ones.
MpcVariantSettings = variant_settings_class(MpcParams, "MpcVariantSettings",
                                            exclude=("variant", "qp"))


@dataclass
class MpcConfig(MpcParams):
    """Parameters of the centroidal MPC, with per-variant settings.

    In a scenario YAML::

        mpc:
          w_theta: [200, 200, 100]        # shared by every variant
          variants:
            mit: {w_theta: [25, 25, 1000], w_p: [200, 200, 5000]}

    :meth:`resolved` gives the configuration one variant runs with.
    """

    # Per-variant settings: variant name -> the MpcParams fields that variant uses
    # instead of the shared ones above (Scenario.with_controller applies them).
    variants: dict[str, MpcVariantSettings] = field(default_factory=dict)

    def validate(self) -> None:
        """Raise ValueError naming the first bad field (``variants.mit.w_p ...`` for one of
        a variant's settings)."""
        super().validate()
        validate_variant_settings(self, MpcParams, VARIANTS)

    def resolved(self, variant: str) -> "MpcConfig":
        """The configuration of ``variant``: its settings over the shared fields, with
        ``variant`` set and no variants left (what a run records in its scenario.yaml)."""
        if variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
        settings = self.variants.get(variant)
        if settings is None:
            return dataclasses.replace(self, variant=variant, variants={})
        return apply_variant_settings(self, settings, variant=variant, variants={})
