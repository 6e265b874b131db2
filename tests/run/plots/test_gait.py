"""The gait diagram's numbers: the share of the time the measured contact agrees with the plan."""

import numpy as np

from drake_qmpc.run.plots.gait import stance_agreement
from tests.run.conftest import make_synthetic_logs
from tests.run.plots.conftest import with_contacts


def test_stance_agreement_counts_the_lift_off_against_the_plan():
    logs = with_contacts(make_synthetic_logs())
    share = stance_agreement(logs)
    # Plan from t = 0.01 (first solve): 100 samples; FL disagrees on 0.50 ... 0.69 (20).
    np.testing.assert_allclose(share, [0.8, 1.0, 1.0, 1.0])
    assert stance_agreement(make_synthetic_logs()) is None  # no measured forces logged
