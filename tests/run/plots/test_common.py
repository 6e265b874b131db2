"""The push windows read from the logs."""

import pytest

from drake_qmpc.run.plots.common import push_windows_of
from tests.run.conftest import make_synthetic_logs
from tests.run.plots.conftest import with_contacts


def test_push_windows_from_the_wrench_log():
    logs = with_contacts(make_synthetic_logs())
    (window,) = push_windows_of(logs)
    # Samples 0.30 ... 0.39 are on; each holds half a sample either side.
    assert window == pytest.approx((0.295, 0.395))
    assert push_windows_of(make_synthetic_logs()) == []
