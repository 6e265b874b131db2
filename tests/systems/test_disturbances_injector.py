"""StateFaultInjector: NaN on every entry, or on the base's only, inside its windows."""

import numpy as np

from drake_qmpc.core.disturbances import TimeWindow
from drake_qmpc.systems.disturbances import StateFaultInjector


def _out(injector, x, t):
    context = injector.CreateDefaultContext()
    context.SetTime(t)
    injector.get_input_port().FixValue(context, x)
    return injector.get_output_port().Eval(context)


def test_the_base_window_nans_the_base_only_and_the_state_window_everything():
    x = np.arange(8.0)
    injector = StateFaultInjector(8, [TimeWindow(2.0, 3.0)], [TimeWindow(0.5, 1.0)], [0, 1, 2])
    assert np.array_equal(_out(injector, x, 0.2), x)
    base = _out(injector, x, 0.7)
    assert np.all(np.isnan(base[:3])) and np.array_equal(base[3:], x[3:])
    assert np.array_equal(_out(injector, x, 1.0), x)  # [start, end)
    assert np.all(np.isnan(_out(injector, x, 2.5)))


def test_weak_and_cut_motors_clip_and_zero_the_commanded_torques():
    from drake_qmpc.core.disturbances import MotorCut
    from drake_qmpc.systems.disturbances import MotorFaults

    limits = np.full(12, 10.0)
    motors = MotorFaults(limits, 0.5, [MotorCut(joint=4, start=1.0, end=1.2)])
    tau = np.linspace(-9.0, 9.0, 12)
    context = motors.CreateDefaultContext()
    motors.get_input_port().FixValue(context, tau)
    context.SetTime(0.5)
    assert np.array_equal(motors.get_output_port().Eval(context), np.clip(tau, -5.0, 5.0))
    context.SetTime(1.1)
    out = motors.get_output_port().Eval(context)
    assert out[4] == 0.0 and np.array_equal(np.delete(out, 4),
                                            np.delete(np.clip(tau, -5.0, 5.0), 4))
