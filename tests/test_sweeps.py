"""Long sweeps (`make test-slow`): the LQR region of attraction and the push length of Sec. 4.3.2."""

import math

import numpy as np
import pytest

from controller import ControllerParams
from orchestrator.engines.direct import simulate_direct
from orchestrator.runtypes import Setup
from plant import Pulse

pytestmark = pytest.mark.slow


def balanced(x0_deg, controller, **kw):
    x0 = (math.radians(x0_deg[0]), math.radians(x0_deg[1]), 0.0, 0.0)
    rows = simulate_direct(Setup(controller=controller, x0=x0, **kw))
    return abs(rows["theta_b_deg"][-1]) < 0.01, rows


def test_lqr_region_of_attraction_grid_eq_4_18():
    """On a 0.1° grid the largest stable |θb| with θp = 1.2° is 0.6° (Eq. 4.18), both signs of θb."""
    lqr = ControllerParams(strategy="lqr")
    stable = {tb: balanced((tb, 1.2), lqr, stop_time=4.0)[0] for tb in np.round(np.arange(-1.0, 1.01, 0.1), 1)}
    assert all(stable[tb] for tb in stable if abs(tb) <= 0.6)
    assert not stable[0.7] and not stable[1.0]


def test_push_length_that_reproduces_fig_4_30():
    """Errata 6: 5.1 Nm for 100 ms gives θb ≈ −4.5° and τ ≈ −47.5 Nm; 1 ms gives almost nothing."""
    results = {}
    for duration in (0.001, 0.05, 0.09, 0.1, 0.105):
        ok, rows = balanced((0.0, 0.0), ControllerParams(), stop_time=4.0, disturbance=Pulse(5.1, 1.0, duration))
        results[duration] = (ok, rows["theta_b_deg"].min(), rows["tau"].min())
    assert results[0.001][1] > -0.05
    assert results[0.1][0] and results[0.1][1] == pytest.approx(-4.5, abs=0.1)
    assert results[0.1][2] == pytest.approx(-47.5, abs=4.0)
    assert not results[0.105][0], "a 105 ms push leaves the LQR workspace β2 = 100°"
