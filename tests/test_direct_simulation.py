"""Direct simulation (ideal actuator, thesis limit model) against the thesis's claims."""

import math

import numpy as np
import pytest

from controller import ControllerParams
from motor import MotorParams
from orchestrator.engines.direct import simulate_direct
from orchestrator.runtypes import Rates, Setup
from plant import Pulse

d = math.radians


def run(controller, x0_deg, stop_time=5.0, **kw):
    x0 = (d(x0_deg[0]), d(x0_deg[1]), 0.0, 0.0)
    return simulate_direct(Setup(controller=controller, x0=x0, stop_time=stop_time, **kw))


def pd_only(kp, zeta=0.2):
    """PFL PD (Eq. 4.35, u0 = 0) with the balance controller kept out of reach."""
    return ControllerParams(strategy="pfl_pd", kp=kp, kd=zeta * 2 * math.sqrt(kp), balance=False)


def test_lqr_from_the_edge_of_its_region_of_attraction_stabilises_eq_4_18():
    rows = run(ControllerParams(strategy="lqr"), (0.6, 1.2))
    assert abs(rows["theta_b_deg"][-1]) < 1e-4 and abs(rows["theta_p_deg"][-1]) < 1e-3
    assert np.all(rows["at_limit_b"] == 0) and np.all(rows["mode"] == 3)


def test_lqr_outside_its_region_of_attraction_falls_eq_4_18():
    """Anti-test: the region is sharp: 0.7° on the bicycle already falls to the limit."""
    rows = run(ControllerParams(strategy="lqr"), (0.7, 1.2))
    assert rows["at_limit_b"][-1] == 1 and rows["theta_b_deg"][-1] == pytest.approx(30.0)


def test_pd_kp_700_from_the_limits_drives_bicycle_to_the_other_limit_fig_4_24():
    rows = run(pd_only(700.0), (30.0, 110.0))
    assert rows["theta_b_deg"][-1] == pytest.approx(-30.0) and rows["at_limit_b"][-1] == -1
    assert rows["theta_p_deg"].min() == pytest.approx(-58.0, abs=2.0), "θp first swings to about −58°"
    assert abs(rows["theta_p_deg"][-1]) < 0.01


def test_pd_kp_700_from_30_40_does_not_lift_the_bicycle_fig_4_25():
    rows = run(pd_only(700.0), (30.0, 40.0))
    assert rows["theta_b_deg"].min() > 15.0 and rows["theta_b_deg"][-1] == pytest.approx(30.0)


def test_pd_kp_7000_from_30_40_lifts_the_bicycle_fig_4_26():
    rows = run(pd_only(7000.0), (30.0, 40.0))
    assert rows["theta_b_deg"][-1] == pytest.approx(-30.0)
    assert np.abs(rows["tau"]).max() > 66.0, "the torque exceeds what the motor can give (Sec. 4.3.2)"


def test_motor_in_the_loop_balances_a_push():
    """LQR balance with the DC motor drive: a 5.1 Nm, 100 ms push is absorbed within current limits."""
    setup = Setup(controller=ControllerParams(), motor=MotorParams(), x0=(d(0.5), d(1.0), 0.0, 0.0),
                  disturbance=Pulse(5.1, 3.0, 0.1), stop_time=6.0)
    rows = simulate_direct(setup)
    assert abs(rows["theta_b_deg"][-1]) < 0.01
    assert np.abs(rows["i_a"]).max() <= MotorParams().I_max + 1e-9
    assert np.abs(rows["v_a"]).max() <= 24.0 + 1e-9


def test_recording_rows_and_rates():
    rows = run(ControllerParams(strategy="lqr"), (0.6, 1.2), stop_time=0.5)
    assert len(rows) == 501 and rows["time"][-1] == pytest.approx(0.5)
    np.testing.assert_allclose(np.diff(rows["time"]), 1e-3, rtol=1e-9)
    assert rows["theta_b_deg"][0] == pytest.approx(0.6)


def test_non_integer_rate_ratio_is_refused():
    with pytest.raises(ValueError, match="not an integer multiple"):
        run(ControllerParams(), (0.6, 1.2), stop_time=0.1, rates=Rates(controller=1.5e-4))


def test_reflected_rotor_inertia_slows_the_pendulum():
    """MotorParams.reflect_rotor_inertia puts ½·J_rotor·(θ̇b + R·θ̇p)² into the plant (0.389 kg m² at the joint)."""
    base = dict(controller=ControllerParams(strategy="lqr"), x0=(d(0.5), d(1.0), 0.0, 0.0), stop_time=0.2)
    plain = simulate_direct(Setup(motor=MotorParams(), **base))
    heavy = simulate_direct(Setup(motor=MotorParams(reflect_rotor_inertia=True), **base))
    # same torque command at first, more than three times the pendulum's inertia: a much slower start
    assert abs(heavy["omega_p"][10]) < 0.4 * abs(plain["omega_p"][10])
