"""The MPC quadratic program (30)-(31): assembly in numpy, solved through Drake.

``minimize  sum_k ||e_k||^2_{W_k} + ||f||^2_{W_f}  subject to (5) for all i, k``

with ``e_k = x_k^ref - x_k`` (31) and ``x = A f + b`` from
:func:`drake_qmpc.core.centroidal.prediction_matrices`. As in the paper's
``C = 3 sum_k N_k``, only stance feet carry decision variables; the swing feet's forces
are exactly zero.

Solved by default with Drake's ``MathematicalProgram`` and ``OsqpSolver``: one program per
number of decision variables is built once and its coefficients are updated in place each
call; other backends (Drake's Clarabel, DAQP, ProxQP) sit behind the same interface in
:mod:`drake_qmpc.core.qp_backends`, chosen by ``MpcConfig.backend``. A failed, inaccurate
or non-finite solve never reaches the caller: it gets a flagged fallback plan instead
(the previous plan shifted by one step, or a static weight distribution over the stance
feet).

The 100 Hz path does no Python loop over the horizon: the prediction comes factored from
:func:`~drake_qmpc.core.centroidal.prediction_factors` and only the stance columns of A
are gathered; the constraint rows of every contact count are built once.
"""


import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from drake_qmpc.core.centroidal import (
    STATE_DIM,
    VARIANTS,
    check_inertia,
    condensed_matrix,
    is_rotation,
    prediction_factors,
    prediction_matrices,
)
from drake_qmpc.core.constants import GRAVITY_W
from drake_qmpc.core.friction import friction_pyramid, friction_violation, tangent_basis
from drake_qmpc.core.mit_model import rpy_of
from drake_qmpc.core.qp_backends import QpData, QpOptions, check_backend, make_backend
from drake_qmpc.core.so3 import log_so3
from drake_qmpc.core.variant_settings import (
    apply_variant_settings,
    validate_variant_settings,
    variant_settings_class,
)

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
            raise ValueError(f"mu must be nonnegative, got {self.mu}")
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


def _read_only(*arrays) -> None:
    """Freeze the arrays of an immutable value (copies shared by Drake stay unchanged)."""
    for a in arrays:
        if isinstance(a, np.ndarray):
            a.setflags(write=False)


@dataclass(frozen=True)
class MpcReference:
    """Reference states over the horizon, k = 1..K, world frame (immutable)."""

    p: np.ndarray  # (K, 3) CoM positions [m]
    v: np.ndarray  # (K, 3) CoM velocities [m/s]
    R: np.ndarray  # (K, 3, 3) orientations R_WB
    w: np.ndarray  # (K, 3) angular velocities w_WB_W [rad/s]

    def __post_init__(self) -> None:
        _read_only(self.p, self.v, self.R, self.w)

    def __deepcopy__(self, memo) -> "MpcReference":
        return self  # immutable: a copy may share it


@dataclass(frozen=True)
class MpcCommand:
    """What the MPC needs from the motion generator at one time (immutable; the value of
    the ``mpc_command`` port)."""

    time: float  # [s]
    reference: MpcReference  # states x_1..x_K to track
    schedule: np.ndarray  # (n_feet, K) bool, True = stance at step k
    feet: np.ndarray  # (K, n_feet, 3) world contact points over the horizon [m]

    def __post_init__(self) -> None:
        _read_only(self.schedule, self.feet)

    def __deepcopy__(self, memo) -> "MpcCommand":
        return self  # immutable: a copy may share it


@dataclass(frozen=True)
class MpcSolution:
    """The MPC's answer: the whole force plan and what it predicts (immutable)."""

    forces: np.ndarray  # (K, n_feet, 3) world contact forces [N], zero for swing feet
    states: np.ndarray  # (K, 12) predicted x_1..x_K = [p, pdot, dtheta (mit: rpy), omega]
    status: str  # "solved", "solved_inaccurate", or why the fallback was used
    fallback: bool  # True when `forces` is a fallback plan, not an optimal one
    solve_time_s: float  # wall time of the whole update: prediction, assembly, solve [s]
    iterations: int = 0
    n_vars: int = 0
    schedule: np.ndarray | None = None  # (n_feet, K) bool contact schedule it was solved for
    build_time_s: float = 0.0  # of which: prediction, reference and QP assembly [s]
    qp_time_s: float = 0.0  # of which: the backend's solve [s]
    n_constraints: int = 0  # rows of C x <= d

    @property
    def first_forces(self) -> np.ndarray:
        """(n_feet, 3) forces to apply now, f_0."""
        return self.forces[0]

    def __post_init__(self) -> None:
        _read_only(self.forces, self.states, self.schedule)

    def __deepcopy__(self, memo) -> "MpcSolution":
        # Immutable (frozen, read-only arrays). Drake copies abstract state and port values
        # by deep copy (several times per MPC update); sharing this one is the same.
        return self


def stance_columns(schedule: np.ndarray) -> np.ndarray:
    """Indices into f (k outer, foot i, axis inner) of the stance feet's forces, (3 n_c,)."""
    stance = np.asarray(schedule, dtype=bool).T.reshape(-1)  # (K n_feet,)
    return (np.flatnonzero(stance)[:, None] * 3 + np.arange(3)).reshape(-1)


def constraint_rows(N_face: np.ndarray, b_face: np.ndarray, n_contacts: int
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (5) for ``n_contacts`` stance forces: ``C f_s <= d``, (6 n, 3 n) and (6 n,).

    Args:
        N_face, b_face: (3, 6), (6,) of one stance foot (:func:`friction_pyramid`).
    """
    return np.kron(np.eye(n_contacts), N_face.T), np.tile(b_face, n_contacts)


def assemble_qp(As, b, x_ref, state_weights, force_weights, C, d, columns) -> QpData:
    """The QP (30) in the stance forces only, from the stance columns ``As`` of A:
    ``H = 2 (As^T W As + W_f)``, ``g = 2 As^T W (b - x_ref)``.

    Args:
        As: (12K, n) stance columns of A; b, x_ref: (12K,).
        state_weights: (12K,) diagonal of W; force_weights: (n,) diagonal of W_f.
        C, d: (m, n), (m,) constraint rows of the stance feet.
        columns: (n,) the stance columns' indices into f (:func:`stance_columns`).
    """
    WA = As * state_weights[:, None]
    H = As.T @ WA
    H += H.T  # 2 As^T W As, exactly symmetric
    H.reshape(-1)[:: len(H) + 1] += 2.0 * force_weights  # the diagonal
    g = 2.0 * (WA.T @ (b - x_ref))
    return QpData(H=H, g=g, C=C, d=d, columns=columns)


def com_state(p_WB, v_WB, R_WB, w_WB, com_B) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity of a point fixed in the base (the CoM of the MPC's model) from
    the base's pose and twist: ``p_WC = p_WB + R_WB c_B``, ``v_WC = v_WB + w x (R_WB c_B)``.

    Args:
        p_WB, v_WB: (3,) base origin position [m] and velocity [m/s] in world.
        R_WB: (3, 3) base orientation; w_WB: (3,) angular velocity in world [rad/s].
        com_B: (3,) the point in the base frame [m].
    """
    r = np.asarray(R_WB, dtype=float) @ np.asarray(com_B, dtype=float)
    return np.asarray(p_WB, dtype=float) + r, np.asarray(v_WB, dtype=float) + np.cross(w_WB, r)


def com_reference(reference: MpcReference, com_B) -> MpcReference:
    """The reference of a point fixed in the base (the CoM) from a reference of the base
    origin: :func:`com_state` at every step of the horizon."""
    r = np.asarray(reference.R) @ np.asarray(com_B, dtype=float)  # (K, 3)
    return MpcReference(p=np.asarray(reference.p) + r,
                        v=np.asarray(reference.v) + np.cross(reference.w, r),
                        R=reference.R, w=reference.w)


def mit_rpy_reference(R_ref: np.ndarray, R0: np.ndarray) -> np.ndarray:
    """The ``mit`` variant's attitude reference: roll, pitch, yaw of each ``R_ref_k``, (K, 3).

    MIT's reference (``ConvexMPCLocomotion::updateMPCIfNeeded``, ``trajAll``) is in rpy and
    its yaw continues from the current yaw (``trajAll[2] = rpy[2]``, then ``+= dt *
    yaw_rate``). Here the yaw of the reference is unwrapped to lie within pi of the
    current yaw of ``R0`` at k = 1 and continuous along the horizon, so a yaw near +-pi
    has no 2 pi jump in the error.
    """
    rpy = rpy_of(R_ref)
    yaw = rpy[:, 2]
    step = np.empty_like(yaw)  # yaw_ref_1 - yaw_0, then yaw_ref_k - yaw_ref_{k-1}
    step[0] = yaw[0] - math.atan2(R0[1, 0], R0[0, 0])
    step[1:] = yaw[1:] - yaw[:-1]
    # Each step wrapped to [-pi, pi) and summed: yaw unwrapped from the current one.
    rpy[:, 2] = (yaw[0] - step[0]) + np.cumsum((step + math.pi) % (2.0 * math.pi) - math.pi)
    return rpy


def static_forces(schedule, mass: float, f_min: float, f_max: float,
                  gravity=GRAVITY_W) -> np.ndarray:
    """Weight spread evenly over the stance feet at every step, (K, n_feet, 3) [N]."""
    schedule = np.asarray(schedule, dtype=bool)
    n_feet, K = schedule.shape
    forces = np.zeros((K, n_feet, 3))
    weight = -mass * float(gravity[2])
    for k in range(K):
        n = int(schedule[:, k].sum())
        if n:
            forces[k, schedule[:, k], 2] = np.clip(weight / n, f_min, f_max)
    return forces


class CentroidalMpcSolver:
    """Builds and solves the MPC QP (30) each control step.

    A description, not a memory: the previous plan (warm start, fallback shift) is an
    argument of :meth:`solve` and the new plan its result, so the caller keeps the MPC's
    state (the ``CentroidalMpc`` system keeps it in its Context). What the object holds
    is fixed by the configuration, or a cache of pure functions of it (the constraint
    rows per contact count, the backend's programs per QP size).

    Usage::

        mpc = CentroidalMpcSolver(MpcConfig(variant="proposed"))
        sol = mpc.solve(p0, v0, R0, w0, feet, schedule, reference)
        sol = mpc.solve(p0, v0, R0, w0, feet, schedule, reference, previous=sol)
        f_now = sol.first_forces

    Args:
        config: the MPC's parameters.
        gravity: (3,) [m/s^2]; normal: (3,) contact normal of every foot.

    Raises:
        ValueError: a bad configuration field, or a backend that is not installed.
    """

    def __init__(self, config: MpcConfig, *, gravity=GRAVITY_W, normal=(0.0, 0.0, 1.0)):
        config.validate()
        self.config = config
        self.gravity = np.asarray(gravity, dtype=float)
        self.inertia_body = check_inertia(np.diag(np.asarray(config.inertia, dtype=float)))
        self.N_face, self.b_face = friction_pyramid(config.mu, normal, config.f_min,
                                                    config.f_max)
        self.normal = np.asarray(normal, dtype=float)
        n, o, t = tangent_basis(self.normal)
        self._basis = np.column_stack([o, t, n])  # world <- contact frame
        self._weights = config.state_weights()
        self._w_f = np.asarray(config.w_f, dtype=float)
        self._state_weights = np.tile(self._weights, int(config.horizon))
        self.backend = make_backend(config.backend, config.qp)
        # Caches (pure functions of the configuration): constraint rows C, d and force
        # weights per contact count; stance columns per schedule.
        self._rows: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._columns: dict[bytes, np.ndarray] = {}

    def initial_plan(self, n_feet: int = 4) -> MpcSolution:
        """The plan before the first solve: the weight spread over all feet, with status
        ``"initial"`` (not a fallback: nothing has been solved yet)."""
        K = self.config.horizon
        schedule = np.ones((n_feet, K), bool)
        cfg = self.config
        return MpcSolution(forces=static_forces(schedule, cfg.mass, cfg.f_min, cfg.f_max,
                                                self.gravity),
                           states=np.zeros((K, STATE_DIM)), status="initial", fallback=False,
                           solve_time_s=0.0, schedule=schedule)

    # ------------------------------------------------------------------------------
    def solve(self, p0, v0, R0, w0, feet, schedule, reference: MpcReference, *,
              previous: MpcSolution | None = None, inject_failure: bool = False
              ) -> MpcSolution:
        """One MPC update: predict, assemble, solve; never raises on a bad solve.

        Args:
            p0, v0: (3,) CoM position [m] and velocity [m/s] in world.
            R0: (3, 3) base orientation; w0: (3,) w_WB_W [rad/s].
            feet: (n_feet, 3) or (K, n_feet, 3) world contact points [m].
            schedule: (n_feet, K) bool, True where the foot is in stance at step k.
            reference: states x_1..x_K to track.
            previous: the plan of the previous update (its forces warm-start the QP and,
                shifted by one step, are the fallback), or None before the first solve.
            inject_failure: treat the solve as failed (fault injection in tests and
                robustness studies).

        Returns:
            The optimal plan, or a plan with ``fallback=True`` and the reason in ``status``.
        """
        cfg = self.config
        K = cfg.horizon
        t_start = time.perf_counter()
        if previous is not None and previous.status == "initial":
            previous = None  # the placeholder of initial_plan() is not a solved plan
        schedule = np.asarray(schedule, dtype=bool)
        if schedule.flags.writeable:  # the plan keeps it: a frozen copy, not the caller's
            schedule = schedule.copy()
            schedule.setflags(write=False)
        n_feet = np.asarray(feet).shape[-2]
        if schedule.shape != (n_feet, K):
            raise ValueError(f"schedule must have shape ({n_feet}, {K}), got {schedule.shape}")
        try:
            p0, v0, R0, w0, feet_k = self._checked_state(p0, v0, R0, w0, feet)
            x_ref = self.reference_vector(reference, R0)
        except ValueError as err:
            return self._fallback(previous, schedule, f"invalid_input: {err}", t_start, K,
                                  n_feet)
        if not schedule.any():
            return self._fallback(previous, schedule, "no_stance_foot", t_start, K, n_feet)
        RB, b = prediction_factors(cfg.mass, self.inertia_body, p0, v0, R0, w0, feet_k,
                                   cfg.dt, K, cfg.variant, self.gravity)
        key = schedule.tobytes()
        columns = self._columns.get(key)
        if columns is None:
            columns = self._columns[key] = stance_columns(schedule)
        As = condensed_matrix(RB, K, columns)
        C, d, force_weights = self._constraint_rows(len(columns) // 3)
        qp = assemble_qp(As, b, x_ref, self._state_weights, force_weights, C, d, columns)
        t_built = time.perf_counter()
        guess = None
        if self.backend.warm_starts and previous is not None \
                and previous.forces.shape == (K, n_feet, 3):
            guess = previous.forces.reshape(-1)[columns]
        result = self.backend.solve(qp, guess)
        t_solved = time.perf_counter()
        x, status = result.x, result.status
        if inject_failure:
            x, status = None, "injected_failure"
        if x is None:
            return self._fallback(previous, schedule, status, t_start, K, n_feet, RB, b)
        viol = float((C @ x - d).max())  # NaN if x is not finite
        if not viol <= cfg.constraint_tolerance:
            return self._fallback(previous, schedule, f"{status}_violates_constraints",
                                  t_start, K, n_feet, RB, b)
        f_full = np.zeros(3 * n_feet * K)
        f_full[columns] = x
        forces = f_full.reshape(K, n_feet, 3)
        if viol > 0.0:
            # Project tiny residuals onto the bounds so what leaves here satisfies (5).
            forces = self._project(forces, schedule)
            x = forces.reshape(-1)[columns]
        return MpcSolution(
            forces=forces,
            states=(As @ x + b).reshape(K, STATE_DIM),
            status=status,
            fallback=False,
            solve_time_s=time.perf_counter() - t_start,
            iterations=result.iterations,
            n_vars=len(columns),
            schedule=schedule,
            build_time_s=t_built - t_start,
            qp_time_s=t_solved - t_built,
            n_constraints=len(d),
        )

    def reference_vector(self, ref: MpcReference, R0: np.ndarray) -> np.ndarray:
        """Stack x_k^ref = [p, pdot, dtheta_ref = log(R_ref_k R0^T), omega] for k = 1..K
        (``mit``: [p, pdot, rpy_ref_k, omega], :func:`mit_rpy_reference`)."""
        K = self.config.horizon
        p, v = np.asarray(ref.p, float), np.asarray(ref.v, float)
        R, w = np.asarray(ref.R, float), np.asarray(ref.w, float)
        ok = (p.shape == (K, 3) and v.shape == (K, 3) and R.shape == (K, 3, 3)
              and w.shape == (K, 3) and np.isfinite(p.sum() + v.sum() + R.sum() + w.sum()))
        if not ok:
            for name, arr, shape in (("p", p, (K, 3)), ("v", v, (K, 3)), ("R", R, (K, 3, 3)),
                                     ("w", w, (K, 3))):
                if arr.shape != shape:
                    raise ValueError(
                        f"reference.{name} must have shape {shape}, got {arr.shape}")
                if not np.all(np.isfinite(arr)):
                    raise ValueError(f"reference.{name} contains non-finite values")
        x_ref = np.empty((K, 4, 3))
        x_ref[:, 0], x_ref[:, 1], x_ref[:, 3] = p, v, w
        if self.config.variant == "mit":
            x_ref[:, 2] = mit_rpy_reference(R, R0)
        else:
            x_ref[:, 2] = log_so3(R @ np.asarray(R0, dtype=float).T)
        return x_ref.reshape(-1)

    # ------------------------------------------------------------------------------
    def _checked_state(self, p0, v0, R0, w0, feet):
        """The state as float arrays; on anything wrong, prediction_matrices' ValueError."""
        p0, v0, R0, w0, feet = (np.asarray(a, dtype=float) for a in (p0, v0, R0, w0, feet))
        K = self.config.horizon
        # One finite check for all (a NaN or inf anywhere makes the sum non-finite).
        ok = (p0.shape == (3,) and v0.shape == (3,) and R0.shape == (3, 3)
              and w0.shape == (3,) and feet.shape[-1:] == (3,)
              and (feet.ndim == 2 or (feet.ndim == 3 and feet.shape[0] == K))
              and feet.shape[-2] >= 1
              and np.isfinite(p0.sum() + v0.sum() + R0.sum() + w0.sum() + feet.sum())
              and is_rotation(R0))
        if not ok:
            # The full checks, for the message that names the argument (never returns).
            cfg = self.config
            prediction_matrices(cfg.mass, self.inertia_body, p0, v0, R0, w0, feet, cfg.dt,
                                K, cfg.variant, self.gravity)
            raise ValueError("invalid state")  # pragma: no cover
        if feet.ndim == 2:
            feet = np.broadcast_to(feet, (K,) + feet.shape)
        return p0, v0, R0, w0, feet

    def _constraint_rows(self, n_contacts: int):
        rows = self._rows.get(n_contacts)
        if rows is None:
            # Shared by every QP of this size: backends must not modify them (they stay
            # writable because DAQP's wrapper takes writable buffers only).
            C, d = constraint_rows(self.N_face, self.b_face, n_contacts)
            wf = np.tile(self._w_f, n_contacts)
            rows = self._rows[n_contacts] = (C, d, wf)
        return rows

    def _project(self, forces, schedule):
        """Clip residuals (at most ``constraint_tolerance``) so (5) holds exactly."""
        basis = self._basis
        local = forces @ basis  # (K, n_feet, 3) in (o, t, n)
        fn = np.clip(local[..., 2], self.config.f_min, self.config.f_max)
        lim = self.config.mu * fn
        local = np.stack([np.clip(local[..., 0], -lim, lim), np.clip(local[..., 1], -lim, lim),
                          fn], axis=-1)
        local[~schedule.T] = 0.0
        return local @ basis.T

    def _fallback(self, previous, schedule, status, t_start, K, n_feet, RB=None, b=None
                  ) -> MpcSolution:
        cfg = self.config
        forces = None
        static = static_forces(schedule, cfg.mass, cfg.f_min, cfg.f_max, self.gravity)
        if previous is not None and previous.forces.shape == (K, n_feet, 3):
            # The previous plan one step on; its last step filled with the static weight
            # distribution, so consecutive fallbacks end in it rather than in the plan's tail.
            # (Successive fallbacks keep shifting the same plan forward in time.)
            shifted = np.concatenate([previous.forces[1:], static[-1:]])
            viol = friction_violation(shifted, schedule.T, cfg.mu, self.normal, cfg.f_min,
                                      cfg.f_max)
            if viol <= 1e-9:
                forces = shifted
        if forces is None:
            forces = static
            status_src = "static"
        else:
            status_src = "shifted"
        if RB is not None:
            states = (condensed_matrix(RB, K) @ forces.reshape(-1) + b).reshape(K, STATE_DIM)
        else:
            states = np.zeros((K, STATE_DIM))
        return MpcSolution(forces=forces, states=states,
                           status=f"{status}; fallback={status_src}", fallback=True,
                           solve_time_s=time.perf_counter() - t_start, schedule=schedule)
