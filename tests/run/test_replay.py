"""Replays recorded from the logs: robots side by side, ghost, follow marker, force arrows."""

import base64
import re

import numpy as np
import pytest

from drake_qmpc.run.replay import FOLLOW_PATH, RecordReplay, ReplayTrack, track_offsets
from drake_qmpc.scenario import Scenario
from tests.table1 import AddTable1


def _commands(page: str) -> list[bytes]:
    payloads = re.findall(
        r'fetch\("data:application/octet-[a-z]+;base64,([A-Za-z0-9+/=]+)"\)', page)
    return [base64.b64decode(p) for p in payloads]


def _logs(x0: float) -> dict:
    """A robot standing level at (x0 + 0.5 t, 0, 0.3) over 0.5 s, its feet pushed 30 N up."""
    t = np.arange(0.0, 0.5 + 1e-9, 0.01)
    x = np.zeros((t.size, 37))
    x[:, 0] = 1.0
    x[:, 4] = x0 + 0.5 * t
    x[:, 6] = 0.3
    x[:, 7:19] = np.array(AddTable1().model.q_nominal)
    ref = np.zeros((t.size, 12))
    ref[:, 0] = 0.5 * t
    ref[:, 2] = 0.3
    legs = np.zeros((t.size, 52))
    legs[:, 0:12] = np.array(AddTable1().model.q_nominal)
    f = np.zeros((t.size, 12))
    f[:, 2::3] = 30.0
    return {"plant_state": {"t": t, "x": x}, "body_reference": {"t": t, "x": ref},
            "leg_reference": {"t": t, "x": legs}, "foot_forces": {"t": t, "x": f},
            "contact_forces": {"t": t, "x": f.copy()}}


def test_track_offsets_center_the_robots():
    np.testing.assert_allclose(track_offsets(1, 1.0), [0.0])
    np.testing.assert_allclose(track_offsets(2, 1.0), [-0.5, 0.5])


def test_both_robots_ghosts_forces_and_follow_marker_in_one_recording():
    page = RecordReplay([ReplayTrack("proposed", Scenario(), _logs(0.0)),
                         ReplayTrack("convex", Scenario(), _logs(0.1))], forces=True, fps=20.0)
    (animation,) = [c for c in _commands(page) if b"set_animation" in c]
    for path in (b"/drake/proposed/", b"/drake/convex/", b"/drake/proposed_reference/",
                 b"/forces/convex/measured/FL", b"/forces/proposed/planned/RR",
                 FOLLOW_PATH.encode()):
        assert path in animation, path
    assert b"scale" in animation  # the arrows' length follows the force
    # The ghosts are translucent, the reference path is drawn, the page follows the robot.
    assert '"/drake/proposed_reference": 0.3' in page
    assert any(b"/reference_path/convex" in c for c in _commands(page))
    assert "controls.target" in page and "qmpc-legend" in page


def test_a_track_without_a_state_is_refused():
    with pytest.raises(ValueError, match="plant_state"):
        RecordReplay([ReplayTrack("proposed", Scenario(), {})])
    with pytest.raises(ValueError, match="at least one"):
        RecordReplay([])
