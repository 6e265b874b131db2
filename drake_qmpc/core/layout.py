"""Named layouts of the vectors on the diagram's ports and in its logs.

One :class:`VectorLayout` per kind of vector: the plant state (and the estimate, which has
its layout), the body state, the leg reference, per-foot vectors, the MPC's solve info.
Code indexes a vector by block name (``x[STATE.q]``), never by literal slices, and the
log files take their column names from here, so a robot with another joint count changes
only the layout it is built with (:func:`plant_state_layout`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from drake_qmpc.core.leg_kinematics import LEG_NAMES

_XYZ = ("x", "y", "z")


class VectorLayout:
    """Named consecutive blocks of a flat vector, and a name for every entry.

    Each block is an attribute holding its ``slice`` (``layout.q``); ``columns`` names
    the entries in order (the log files' column names).

    Args:
        name: what the vector is (for messages).
        blocks: (block name, entry names) in order.
    """

    def __init__(self, name: str, blocks: Sequence[tuple[str, Sequence[str]]]):
        self.name = name
        columns: list[str] = []
        self.blocks: dict[str, slice] = {}
        for block, entries in blocks:
            if block in self.blocks or hasattr(VectorLayout, block):
                raise ValueError(f"{name}: block name {block!r} is taken")
            self.blocks[block] = slice(len(columns), len(columns) + len(entries))
            columns += list(entries)
        if len(set(columns)) != len(columns):
            raise ValueError(f"{name}: column names must be unique")
        self.columns: tuple[str, ...] = tuple(columns)
        self.size = len(columns)
        for block, sl in self.blocks.items():
            setattr(self, block, sl)

    def __repr__(self) -> str:
        blocks = ", ".join(f"{b}[{s.start}:{s.stop}]" for b, s in self.blocks.items())
        return f"VectorLayout({self.name!r}, size={self.size}: {blocks})"

    def unpack(self, x) -> dict:
        """``{block: x[slice]}`` (views of an array)."""
        return {block: x[sl] for block, sl in self.blocks.items()}

    def index(self, block: str) -> int:
        """The index of a one-entry block (``x[layout.index("yaw")]`` is a scalar where
        ``x[layout.yaw]`` is a 1-vector).

        Raises:
            ValueError: if ``block`` is not a block of one entry.
        """
        sl = self.blocks.get(block)
        if sl is None or sl.stop - sl.start != 1:
            raise ValueError(f"{self.name}: {block!r} is not a block of one entry")
        return sl.start


def joint_names(legs: Sequence[str] = LEG_NAMES,
                joints: Sequence[str] = ("hip_abad", "hip_pitch", "knee")) -> tuple[str, ...]:
    """Joint names in leg order: ``FL_hip_abad, FL_hip_pitch, FL_knee, FR_...``."""
    return tuple(f"{leg}_{j}" for leg in legs for j in joints)


def plant_state_layout(joints: Sequence[str]) -> VectorLayout:
    """The state x = [q; v] of a quaternion floating base followed by ``joints``:
    ``quat`` (w, x, y, z), ``p`` (p_WB in W), ``q`` (joint angles), ``w`` (w_WB_W), ``v``
    (v_WB_W), ``qd`` (joint rates). The estimate has the same layout."""
    return VectorLayout("plant_state", [
        ("quat", ("qw", "qx", "qy", "qz")), ("p", _XYZ), ("q", tuple(joints)),
        ("w", ("wx", "wy", "wz")), ("v", ("vx", "vy", "vz")),
        ("qd", tuple(f"{j}_dot" for j in joints))])


def per_foot(name: str, prefix: str, legs: Sequence[str] = LEG_NAMES) -> VectorLayout:
    """(3 n_legs,) vectors of one 3-vector per foot, leg by leg (``prefix_FL_x``, ...)."""
    return VectorLayout(name, [(leg, tuple(f"{prefix}_{leg}_{a}" for a in _XYZ))
                               for leg in legs])


#: Joint names of the 12-joint quadruped, in leg order.
JOINT_NAMES = joint_names()
#: The plant state and the estimate (37,).
STATE = plant_state_layout(JOINT_NAMES)
#: Body state and body reference for logs and plots (12,): [p, rpy, v, w].
BODY_STATE = VectorLayout("body_state", [
    ("p", _XYZ), ("rpy", ("roll", "pitch", "yaw")), ("v", ("vx", "vy", "vz")),
    ("w", ("wx", "wy", "wz"))])
#: The feet's contact points p_WF in world (12,).
FOOT_POSITIONS = per_foot("foot_positions", "p")
#: The MPC's forces f_0 on the feet in world (12,).
CONTACT_FORCES = per_foot("contact_forces", "f")
#: The measured forces of the ground on the feet in world (12,): the plant's contact results.
FOOT_FORCES = per_foot("foot_forces", "f")
#: The MPC's ``solve_info`` (10,).
SOLVE_INFO = VectorLayout("solve_info", [
    ("solve_time_s", ("solve_time_s",)), ("fallback", ("fallback",)),
    ("n_vars", ("n_vars",)), ("iterations", ("iterations",)),
    ("n_solves", ("n_solves",)), ("n_fallbacks", ("n_fallbacks",)),
    ("stance", tuple(f"stance_{leg}" for leg in LEG_NAMES))])
def leg_reference_layout(joints: Sequence[str]) -> VectorLayout:
    """The legs' references (52,): q_ref, qdot_ref, foot-center positions p_BF_ref and
    velocities v_BF_ref in the base frame, stance flags."""
    return VectorLayout("leg_reference", [
        ("q_ref", tuple(f"{j}_ref" for j in joints)),
        ("qd_ref", tuple(f"{j}_dot_ref" for j in joints)),
        ("p_foot", tuple(f"p_BF_{leg}_{a}_ref" for leg in LEG_NAMES for a in _XYZ)),
        ("v_foot", tuple(f"v_BF_{leg}_{a}_ref" for leg in LEG_NAMES for a in _XYZ)),
        ("stance", tuple(f"stance_{leg}" for leg in LEG_NAMES))])


def joint_torques_layout(joints: Sequence[str]) -> VectorLayout:
    """Joint torques in leg order (12,)."""
    return VectorLayout("joint_torques", [("tau", tuple(f"{j}_tau" for j in joints))])


#: The legs' references (52,) and the joint torques (12,) of the canonical joints (the
#: blocks are the same for every 12-joint robot; only the column names differ).
LEG_REFERENCE = leg_reference_layout(JOINT_NAMES)
JOINT_TORQUES = joint_torques_layout(JOINT_NAMES)
#: The torque controller's ``torque_info`` (2,).
TORQUE_INFO = VectorLayout("torque_info", [("fault_count", ("fault_count",)),
                                           ("fault_flag", ("fault_flag",))])
#: The estimators' ``contact_estimate`` (4,): probability (or 0/1) of contact per foot.
CONTACT_ESTIMATE = VectorLayout("contact_estimate", [
    ("contact", tuple(f"contact_{leg}" for leg in LEG_NAMES))])
#: The fall monitor's outputs.
BODY_CONTACT = VectorLayout("body_contact", [("body_contact", ("body_contact",))])
FALL = VectorLayout("fall", [("fell", ("fell",)), ("fall_time_s", ("fall_time_s",))])
#: The velocity command (6,), in the heading frame (the base's yaw frame): forward and
#: lateral speed [m/s], yaw rate [rad/s], base height above the ground [m], roll and pitch
#: offsets [rad]. The diagram's ``command`` input port.
COMMAND = VectorLayout("command", [
    ("v_x", ("v_x",)), ("v_y", ("v_y",)), ("yaw_rate", ("yaw_rate",)),
    ("height", ("height",)), ("roll", ("roll",)), ("pitch", ("pitch",))])
#: The controller's mode (drake_qmpc.core.modes): its number, the reason of its last change
#: and when that was [s].
MODE = VectorLayout("mode", [("mode", ("mode",)), ("reason", ("reason",)),
                             ("entered_at", ("entered_at_s",))])
#: An external wrench on the base [torque (3), force (3)] in world.
WRENCH = VectorLayout("push_wrench", [("torque", ("tx", "ty", "tz")),
                                      ("force", ("fx", "fy", "fz"))])

def log_layouts(joints: Sequence[str] = JOINT_NAMES) -> dict[str, VectorLayout]:
    """The layout of every logged signal, by log name (drake_qmpc.diagram's loggers), for
    a robot whose joints (canonical order) are named ``joints``."""
    return {
        "plant_state": plant_state_layout(joints), "body_state": BODY_STATE,
        "body_reference": BODY_STATE, "contact_forces": CONTACT_FORCES,
        "solve_info": SOLVE_INFO, "joint_torques": joint_torques_layout(joints),
        "torque_info": TORQUE_INFO, "leg_reference": leg_reference_layout(joints),
        "body_contact": BODY_CONTACT, "push_wrench": WRENCH, "fall": FALL,
        "command": COMMAND,
        "contact_estimate": CONTACT_ESTIMATE,
        "foot_forces": FOOT_FORCES, "mode": MODE,
    }


#: The layout of every logged signal of the canonical joint names.
LOG_LAYOUTS: dict[str, VectorLayout] = log_layouts()


def state_block_starts(layout: VectorLayout):
    """The starts of a state layout's blocks quat, p, q, w, v, qd (an int64 array: what
    the compiled estimator kernels index the estimate by), checking their sizes (4, 3, 12,
    3, 3, 12: a 12-joint quadruped)."""
    sizes = {"quat": 4, "p": 3, "q": 12, "w": 3, "v": 3, "qd": 12}
    for block, n in sizes.items():
        sl = layout.blocks.get(block)
        if sl is None or sl.stop - sl.start != n:
            raise ValueError(f"layout {layout!r}: expected the blocks quat (4), p, w, v (3), "
                             f"q, qd (12)")
    return np.array([layout.blocks[b].start for b in sizes], dtype=np.int64)
