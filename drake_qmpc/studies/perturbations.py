"""The seeded perturbation of a run, the same kind for the tuning and for the comparison.

A seed draws, for a robot of mass m and a run of T seconds: estimator noise (:data:`NOISE`),
a horizontal push of :data:`PUSH_PER_KG` N s per kg over 0.1 s at a random heading and a
random time in [1 s, T - 1 s], the ground's friction in :data:`FRICTION`, and an unknown
payload of up to :data:`PAYLOAD_SHARE` of m at a random place on the base. The tuning and
the comparison draw from the same distribution on disjoint seeds (``offset``): a tuned set
is scored on perturbations of the kind it is evaluated on, never on the same ones.
"""

import dataclasses
import math
from functools import lru_cache

import numpy as np

from drake_qmpc.core.disturbances import Push
from drake_qmpc.robots.environment import Payload
from drake_qmpc.robots.loading import LoadQuadrupedModel
from drake_qmpc.robots.spec import load_robot_spec
from drake_qmpc.studies.rows import sensor_noise

#: Estimator noise: position [m], orientation [rad], angular velocity [rad/s], linear
#: velocity [m/s] (as `qmpc sweep`'s).
NOISE = (0.002, 0.005, 0.05, 0.02)
#: The push [N s per kg of the robot], the ground's friction range, the payload's share.
PUSH_PER_KG = 0.25
FRICTION = (0.5, 0.9)
PAYLOAD_SHARE = 0.1
#: Where the tuning's and the comparison's seeds start.
TUNING_OFFSET = 1000
EVALUATION_OFFSET = 10_000


@lru_cache(maxsize=32)
def robot_mass(robot: str) -> float:
    """The robot's total mass [kg] (a name or a robot YAML)."""
    return float(LoadQuadrupedModel(load_robot_spec(robot)).mass)


def draw(seed: int, mass: float, duration: float, offset: int) -> dict:
    """The perturbation of ``seed`` (from ``offset``) for a robot of ``mass`` [kg] and a run
    of ``duration`` [s]: plain numbers (a run spec's)."""
    rng = np.random.default_rng(offset + seed)
    return {"friction": round(float(rng.uniform(*FRICTION)), 4),
            "payload_kg": round(float(rng.uniform(0.0, PAYLOAD_SHARE) * mass), 3),
            "payload_offset": [round(float(rng.uniform(-0.05, 0.05)), 3),
                               round(float(rng.uniform(-0.03, 0.03)), 3), 0.05],
            "push_Ns": round(PUSH_PER_KG * mass, 3),
            "push_heading": round(float(rng.uniform(0.0, 2.0 * math.pi)), 4),
            "push_start_s": round(float(rng.uniform(1.0, max(1.0, duration - 1.0))), 3),
            "noise_seed": int(offset + seed)}


def apply(sc, d: dict):
    """``sc`` under the drawn perturbation ``d`` (:func:`draw`): noise, push (added to the
    scenario's), friction, payload."""
    f = d["push_Ns"] / 0.1
    push = Push(start=d["push_start_s"], duration=0.1,
                force=[f * math.cos(d["push_heading"]), f * math.sin(d["push_heading"]), 0.0])
    return dataclasses.replace(
        sc, sensor_noise=sensor_noise(NOISE, int(d["noise_seed"])),
        pushes=[*sc.pushes, push],
        terrain=dataclasses.replace(sc.terrain, friction=d["friction"]),
        payload=Payload(mass=d["payload_kg"], offset=list(d["payload_offset"])))
