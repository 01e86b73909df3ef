"""The batch engine against the blocks stepped as objects (the classes the FMUs run): the same traces and results.

Per strategy, 24 trajectories from seeded random starts (8 per limit model, some starting on a limit,
some pushed, the strategy's variants: PFL inertia, u0 modes, torque limit), and 20 with the DC motor
drive in the loop. Every recorded column is compared; the angles must agree to 1e-9 rad (the
engine repeats the scalar arithmetic, so they agree exactly), and each run's evaluation must be
``sweeps.evaluate``'s.
"""

import math

import numpy as np
import pytest

from orchestrator.config.scenario import load_scenario
from orchestrator.engines.batch import simulate_batch
from orchestrator.engines.blocks import build
from orchestrator.engines.direct import run_blocks, simulate_direct
from orchestrator.runtypes import RECORD_DTYPE
from orchestrator.studies import sweeps

STOP_TIME = 0.4  # s
LIMIT_MODELS = (0, 1, 2)
BASES = {"lqr": "fig4_04_1khz", "lai": "fig4_11_1khz", "kobayashi": "fig4_14_1khz", "pfl_pd": "fig4_29_1khz",
         "pfl_lqr": "fig4_23_1khz"}
VARIANTS = {
    "lqr": [[], ["controller.limit_torque=true", "controller.tau_max=40"]],
    "lai": [[]],
    "kobayashi": [[], ["controller.balance=false"]],
    "pfl_pd": [["controller.pfl_inertia=1"], ["controller.pfl_inertia=2", "controller.u0_mode=1"],
               ["controller.u0_mode=2"], ["controller.u0_mode=3", "controller.u0_limit=0.5"]],
    "pfl_lqr": [["controller.pfl_inertia=1"], ["controller.pfl_inertia=2"]],
}


def _starts(rng, strategy, i):
    """A start: near upright for the balance laws, anywhere in the workspace for the swing-ups; every
    fifth start on a limit."""
    if strategy in ("lqr", "pfl_lqr"):
        tb, tp = rng.uniform(-3.0, 3.0), rng.uniform(-6.0, 6.0)
        wb, wp = rng.uniform(-0.2, 0.2), rng.uniform(-0.5, 0.5)
    else:
        tb, tp = rng.uniform(-30.0, 30.0), rng.uniform(-110.0, 110.0)
        wb, wp = rng.uniform(-1.0, 1.0), rng.uniform(-4.0, 4.0)
    if i % 5 == 4:
        tb = math.copysign(30.0, tb)
    return [f"plant.theta_b0_deg={tb!r}", f"plant.theta_p0_deg={tp!r}", f"plant.omega_b0={wb!r}",
            f"plant.omega_p0={wp!r}"]


def _points(strategy, n=24, seed=1):
    rng = np.random.default_rng(seed + list(BASES).index(strategy))
    points = []
    for i in range(n):
        variant = VARIANTS[strategy][i % len(VARIANTS[strategy])]
        push = ["disturbance.magnitude=3.0", "disturbance.start=0.1", "disturbance.duration=0.05"] if i % 4 == 1 \
            else ["disturbance.magnitude=0"]
        points.append([f"plant.limit_model={LIMIT_MODELS[i % 3]}", *variant, *push, *_starts(rng, strategy, i)])
    return points


def _compare(scenario, points):
    setups = [scenario.with_set(p).to_setup() for p in points]
    table, traces = simulate_batch(setups, traces=True)
    worst = 0.0
    for point, setup, row, trace in zip(points, setups, table, traces, strict=True):
        if row["status"]:
            with pytest.raises((ValueError, RuntimeError, ArithmeticError)):
                run_blocks(build(setup), setup.disturbance)
            continue
        ref = run_blocks(build(setup), setup.disturbance)
        assert len(trace) == len(ref)
        for name in RECORD_DTYPE.names:
            diff = np.max(np.abs(trace[name] - ref[name]))
            if name.startswith("theta"):
                worst = max(worst, math.radians(diff))
                assert math.radians(diff) <= 1e-9, (point, name)
            else:
                assert diff <= 1e-9 * max(1.0, np.max(np.abs(ref[name]))), (point, name)
        expected = sweeps.evaluate(ref)
        for name in sweeps.RESULT_FIELDS[:-1]:
            assert row[name] == pytest.approx(expected[name], nan_ok=True, rel=0, abs=0), (point, name)
    return table, traces, worst


@pytest.mark.parametrize("strategy", list(BASES))
def test_batch_engine_repeats_the_scalar_path(strategy):
    scenario = load_scenario(BASES[strategy])
    scenario.stop_time = STOP_TIME
    table, traces, worst = _compare(scenario, _points(strategy))
    assert worst == 0.0, "the engine repeats the scalar arithmetic: the angles agree to the last bit"
    ran = table["status"] == 0
    assert ran.sum() >= 20 and set(table["status"]) <= {0, 2}, "at least 20 runs to the end; the others diverged"
    if strategy == "lqr":
        resting = [t for t in traces if t["at_limit_b"][-1] and t["at_limit_p"][-1]]
        assert len(resting) >= 3, "some runs end at rest on both limits (the engine's fixed-point path)"


def test_batch_engine_with_the_motor_drive():
    scenario = load_scenario("default")
    scenario.stop_time = STOP_TIME
    points = []
    for i, strategy in enumerate(list(BASES) * 2):
        start = _points(strategy, n=5, seed=7)[i // len(BASES)]
        points.append([f"controller.strategy={i % 5 + 1}", *start])
    _, traces, worst = _compare(scenario, points)
    assert worst == 0.0
    assert max(np.max(np.abs(t["i_a"])) for t in traces) > 1.0, "the drive carries current"


def test_a_run_the_model_stops_is_an_error_row_in_both_engines():
    """Kobayashi's law divides by θ̇p + ε: started at θ̇p = −ε it has no finite torque."""
    scenario = load_scenario("fig4_14_1khz")
    scenario.stop_time = 0.1
    point = ["plant.omega_p0=-0.001"]
    with pytest.raises(ArithmeticError):
        run_blocks(build(setup := scenario.with_set(point).to_setup()), setup.disturbance)
    with pytest.raises(ValueError, match="stopped at t = 0 s: a non-finite torque or state"):
        simulate_direct(setup)
    scalar = sweeps.run_point(scenario, point)
    batch = sweeps.run_batch(scenario, [point, []])
    assert scalar["error"] == 1 and batch[0]["error"] == 1 and batch[1]["error"] == 0
    assert scalar["balanced"] == batch[0]["balanced"] == 0
    assert math.isnan(scalar["peak_tau"]) and math.isnan(batch[0]["peak_tau"])
    scalar_ok = sweeps.run_point(scenario, [])
    assert batch[1] == pytest.approx(scalar_ok, nan_ok=True, rel=0, abs=0)
    # the same kernels as Python raise ZeroDivisionError where numba's build gives a non-finite number
    ran = [scenario.with_set(p).to_setup() for p in (point, [])]
    for compiled in (True, False):
        table, traces = simulate_batch(ran, traces=True, compiled=compiled)
        assert list(table["status"]) == [2, 0] and list(table["balanced"]) == [0, batch[1]["balanced"]]
        assert len(traces[0]) == 0 and math.isnan(table["peak_tau"][0]), "it stops at its first sample, unrecorded"


def _perturbed(scenario, n, seed, spread=0.1):
    """n seeded plants within ±spread of Table 2.1 (the five parameters), the controller's model nominal."""
    from plant import PlantParams

    rng = np.random.default_rng(seed)
    nominal = PlantParams()
    points = []
    for _ in range(n):
        factors = rng.uniform(1.0 - spread, 1.0 + spread, 5)
        points.append([f"plant.{name}={float(getattr(nominal, name) * f)!r}"
                       for name, f in zip(("m_b", "m_p", "r_b", "r_p", "l"), factors, strict=True)]
                      + [f"controller.{name}={getattr(nominal, name)!r}" for name in ("m_b", "m_p", "r_b", "r_p", "l")])
    return points


@pytest.mark.slow
def test_the_learned_throw_on_the_batch_engine_repeats_the_scalar_path():
    """Throws, flights, identifications and LQR redesigns (numba.objmode) of seeded ±10 % plants, to the last bit
    (`make test` holds one learned throw's numbers on both engines: tests/test_throw.py)."""
    scenario = load_scenario("swingup")
    scenario.stop_time = 2.5
    table, traces, worst = _compare(scenario, [[]] + _perturbed(scenario, 5, seed=11))
    assert worst == 0.0
    assert set(table["status"]) == {0}
    assert max(t["mode"].max() for t in traces) == 3, "a catch: the LQR balances in some run"


def test_compiled_and_uncompiled_engines_agree_bit_for_bit():
    """The same kernels as numba's build and as Python: every strategy, the drive, the sensors, a push."""
    setups = []
    for name, extra in (("fig4_04_1khz", ["disturbance.magnitude=3.0", "disturbance.start=0.1",
                                          "disturbance.duration=0.05"]),
                        ("fig4_11_1khz", ["plant.limit_model=2"]), ("fig4_14_1khz", []), ("fig4_29_1khz", []),
                        ("fig4_23_1khz", ["controller.pfl_inertia=2"]), ("default", ["controller.strategy=4"]),
                        ("swingup", [])):
        scenario = load_scenario(name)
        scenario.stop_time = 0.6
        setups.append(scenario.with_set(extra).to_setup())
    noisy = load_scenario("default_sensors").with_set(["sensors.imu_noise_deg=0.1", "sensors.seed=3",
                                                       "sensors.rate_estimator=3", "sensors.delay=2",
                                                       "sensors.pot_resolution_deg=0.1", "sensors.imu_drift=0.001"])
    noisy.stop_time = 0.6
    setups.append(noisy.to_setup())
    compiled, compiled_traces = simulate_batch(setups, traces=True, compiled=True)
    python, python_traces = simulate_batch(setups, traces=True, compiled=False)
    assert compiled.tobytes() == python.tobytes()
    for a, b in zip(compiled_traces, python_traces, strict=True):
        assert a.tobytes() == b.tobytes()


def test_the_build_is_keyed_by_the_kernels_code_not_their_docstrings():
    from orchestrator.engines import jit

    source = 'def f(x):\n    """Doc."""\n    # a comment\n    return x + 1\n'
    assert jit.code_digest([source]) == jit.code_digest([source.replace("Doc.", "Other doc.")
                                                               .replace("# a comment", "# another")])
    assert jit.code_digest([source]) != jit.code_digest([source.replace("x + 1", "x + 2")])
    names = {path.name for path in jit.build_sources()}
    assert {"kernels.py", "laws.py", "throw.py", "batch.py", "criterion.py", "jit.py"} <= names, \
        "every module that defines a kernel keys the build"
    build = jit.compiled(__import__("orchestrator.engines.batch", fromlist=["run_all"]).run_all)
    simulate_batch([load_scenario("fig4_04_1khz").to_setup()])
    assert jit.cached(build), "the engine's build is in numba's cache, under the kernels' code"
