"""The torque actuator (motor.actuator): its first-order response and its noise, alike on every path.

The lag is exact for a held reference: the torque over the step from t is the response 1 − e^(−(t + h)/T)
at the step's end. The noise is counter-based (the sensors' draw), so the direct simulation, the batch
engine, the blocks as objects and TorqueActuator.fmu give the same numbers for a seed.
"""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import pytest

from motor.actuator import ActuatorParams, TorqueActuator

from conftest import cli, last_error

#: A swing-up with both on: 5 ms of lag, 2 N m of noise (the plant and the actuator at 0.1 ms).
LAG_AND_NOISE = ("actuator.T_tau=0.005", "actuator.sigma_tau=2.0", "actuator.seed=7")
FAST = ("rates.plant=0.0001", "rates.motor=0.0001")


def _scenario(stop: float, *assignments: str):
    from orchestrator.studies.benchmark import with_actuator

    return with_actuator("swingup", stop).with_set(list(assignments))


@pytest.mark.parametrize("T", [1e-3, 5e-3, 20e-3])
def test_the_lag_steps_as_the_exponential_at_the_plant_steps(T):
    """A unit step of τ_ref, steps of 0.1 ms: the torque over step k is 1 − e^(−(k + 1)h/T), the response at the
    step's end (to 1e-14; measured 3e-15 at most)."""
    h = 1e-4
    actuator = TorqueActuator(ActuatorParams(T_tau=T))
    tau = np.array([actuator.step(k * h, h, 1.0) for k in range(2000)])
    exact = 1.0 - np.exp(-(np.arange(2000) + 1) * h / T)
    assert np.abs(tau - exact).max() < 1e-14


def test_the_lag_in_the_loop_is_the_exact_discretisation_of_the_recorded_reference():
    """In a closed-loop run on the batch engine, the recorded torque of each plant step (the output at the plant's
    step) is τ_ref + (τ_before − τ_ref)·e^(−h/T): the kernel's arithmetic, to the bit; and τ lags τ_ref."""
    from orchestrator.engines.direct import simulate_direct

    T, h = 5e-3, 1e-4
    rows = simulate_direct(_scenario(0.3, "actuator.T_tau=0.005", *FAST, "rates.output=0.0001").to_setup())
    a = math.exp(-h / T)
    tau, ref = rows["tau"], rows["tau_ref"]
    # (the last row, at the stop time, starts no step: it holds the torque before it)
    np.testing.assert_array_equal(tau[1:-1], ref[1:-1] + (tau[:-2] - ref[1:-1]) * a)
    assert tau[0] == ref[0] + (0.0 - ref[0]) * a   # from rest
    assert np.abs(tau - ref).max() > 1.0


def test_the_noise_has_the_standard_deviation_asked_for_and_is_held_between_draws():
    """20 000 draws of σ = 2 N m every 1 ms with τ_ref = 0: the measured σ within 3 % (its standard error is
    0.5 %), the mean within 4 standard errors; held over the ten 0.1 ms steps of each draw."""
    sigma, h = 2.0, 1e-4
    actuator = TorqueActuator(ActuatorParams(sigma_tau=sigma, noise_period=1e-3, seed=5))
    tau = np.array([actuator.step(k * h, h, 0.0) for k in range(200_000)]).reshape(-1, 10)
    assert (tau == tau[:, :1]).all()
    draws = tau[:, 0]
    assert abs(draws.std() / sigma - 1.0) < 0.03, draws.std()
    assert abs(draws.mean()) < 4 * sigma / math.sqrt(len(draws))
    other = TorqueActuator(ActuatorParams(sigma_tau=sigma, noise_period=1e-3, seed=6))
    assert other.step(0.0, h, 0.0) != draws[0]


def test_the_defaults_give_the_ideal_actuator_bit_for_bit():
    """No lag, no noise: the system with the actuator gives the run without it, every column, every bit, on the
    batch engine (the direct simulation) and with the blocks as objects."""
    from orchestrator.config.scenario import load_scenario
    from orchestrator.engines.blocks import build
    from orchestrator.engines.direct import run_blocks, simulate_direct

    ideal = load_scenario("swingup")
    ideal.stop_time = 2.0
    actuated = _scenario(2.0)
    assert "actuator" in actuated.instances and ActuatorParams() == actuated.to_setup().actuator
    for run in (lambda s: simulate_direct(s), lambda s: run_blocks(build(s), s.disturbance)):
        a, b = run(ideal.to_setup()), run(actuated.to_setup())
        for column in a.dtype.names:
            np.testing.assert_array_equal(a[column], b[column], err_msg=column)


def test_the_batch_engine_gives_the_blocks_run_with_lag_and_noise_to_the_bit():
    """Lag and noise on: numba's build, the same kernels as Python and the blocks as objects, to the bit; and the
    run differs from the ideal actuator's."""
    from orchestrator.engines.batch import simulate_batch
    from orchestrator.engines.blocks import build
    from orchestrator.engines.direct import run_blocks

    setup = _scenario(2.0, *LAG_AND_NOISE).to_setup()
    compiled = simulate_batch([setup], traces=True)[1][0]
    python = simulate_batch([setup], traces=True, compiled=False)[1][0]
    blocks = run_blocks(build(setup), setup.disturbance)
    for column in compiled.dtype.names:
        np.testing.assert_array_equal(python[column], compiled[column], err_msg=column)
        np.testing.assert_array_equal(blocks[column], compiled[column], err_msg=column)
    ideal = simulate_batch([_scenario(2.0).to_setup()], traces=True)[1][0]
    assert np.abs(compiled["theta_p_deg"] - ideal["theta_p_deg"]).max() > 1.0


def test_the_fmus_give_the_direct_run_with_lag_and_noise(fmu_dir):
    """Controller → TorqueActuator.fmu → plant through the master: the direct simulation's run to 1e-9."""
    from orchestrator.run import simulate

    scenario = _scenario(0.3, *LAG_AND_NOISE, *FAST)
    direct, fmus = simulate(scenario, direct=True), simulate(scenario, fmu_dir=fmu_dir)
    assert len(direct) == len(fmus) == 301
    for column in direct.dtype.names:
        np.testing.assert_allclose(fmus[column], direct[column], rtol=0, atol=1e-9, err_msg=column)


def test_the_fmu_responds_as_the_python_model(load):
    """TorqueActuator.fmu against motor.actuator.TorqueActuator, to the bit."""
    f = load("TorqueActuator").init({"T_tau": 2e-3, "sigma_tau": 1.5, "seed": 4})
    ref = TorqueActuator(ActuatorParams(T_tau=2e-3, sigma_tau=1.5, seed=4))
    h = 1e-4
    for k in range(300):
        tau_ref = 10.0 * math.sin(20.0 * k * h)
        f.set(tau_ref=tau_ref)
        assert f.step(k * h, h) == 0
        assert f.get("tau") == ref.step(k * h, h, tau_ref)


@pytest.mark.parametrize("change,message", [
    ({"T_tau": -1e-3}, "actuator parameter T_tau = -0.001 s is outside its bounds [0.0, 10.0]"),
    ({"sigma_tau": -0.5}, "actuator parameter sigma_tau = -0.5 N m is outside its bounds"),
    ({"noise_period": 0.0}, "actuator parameter noise_period = 0.0 s is outside its bounds"),
    ({"seed": 1.5}, "actuator parameter seed must be an integer"),
])
def test_bad_parameters_are_refused(change, message):
    with pytest.raises(ValueError, match="^" + message.replace("[", r"\[").replace(".", r"\.")):
        ActuatorParams(**change)


@pytest.mark.parametrize("name,value", [("T_tau", -1e-3), ("sigma_tau", -0.5)])
def test_the_fmu_refuses_a_bad_parameter_with_its_reason(load, name, value):
    from fmpy.fmi1 import FMICallException

    f = load("TorqueActuator")
    f.fmu.setupExperiment(startTime=0.0)
    f.fmu.enterInitializationMode()
    with pytest.raises(FMICallException) as exc:
        f.set(**{name: value})
    assert exc.value.status == 3
    message = last_error(f)
    assert f"({name})" in message and "outside its bounds" in message, message


@pytest.mark.parametrize("line,text", [("T_tau = -0.001", "actuator.T_tau = -0.001 s is outside its bounds"),
                                       ("sigma_tau = -1.0", "actuator.sigma_tau = -1.0 N.m is outside its bounds")])
def test_the_cli_refuses_a_bad_parameter_in_one_line_with_exit_2(tmp_path, line, text):
    path = tmp_path / "lagged.toml"
    path.write_text(f'base = "swingup"\nsystem = "ideal_actuator"\nstop_time = 0.01\n[actuator]\n{line}\n'
                    'T_tau = 0.0\nsigma_tau = 0.0\nnoise_period = 0.001\nseed = 0\n'.replace(
                        f"{line.split(' = ')[0]} = 0.0\n", ""), encoding="utf-8")
    done = cli("run", path, "--direct", "--out", tmp_path / "out")
    assert done.returncode == 2, done
    assert text in done.stderr and len(done.stderr.strip().splitlines()) == 1, done.stderr


def test_a_scenario_file_with_the_actuator_runs_its_lag():
    """A scenario of system ideal_actuator with an [actuator] section: its lag reaches the run."""
    from orchestrator.config.scenario import from_dict, scenario_data
    from orchestrator.engines.direct import simulate_direct

    data = scenario_data("swingup")
    data.update(system="ideal_actuator", stop_time=0.05,
                actuator={"T_tau": 0.01, "sigma_tau": 0.0, "noise_period": 1e-3, "seed": 0})
    rows = simulate_direct(from_dict("lagged", data).to_setup())
    assert rows["tau"][0] == pytest.approx(rows["tau_ref"][0] * (1.0 - math.exp(-0.1)), rel=1e-12)


def test_the_benchmark_cases_of_the_actuator_are_drawn_after_the_others():
    """torque noise: σ in 0.5-5 N m, a seed per run; torque response: T in 1-20 ms; the other categories' cases
    as they were before these were added."""
    from orchestrator.studies.benchmark import CATEGORIES, cases

    drawn = {c.category: c for c in cases()}
    assert list(drawn) == list(CATEGORIES)
    noise, lag = drawn["torque noise"], drawn["torque response"]
    assert len(noise.points) == len(lag.points) == 100
    sigmas = [float(a.split("=")[1]) for p in noise.points for a in p if a.startswith("actuator.sigma_tau=")]
    lags = [float(a.split("=")[1]) for p in lag.points for a in p if a.startswith("actuator.T_tau=")]
    assert len(sigmas) == len(lags) == 100
    assert 0.5 <= min(sigmas) and max(sigmas) <= 5.0 and 1e-3 <= min(lags) and max(lags) <= 20e-3
    assert noise.scenario.system == lag.scenario.system == "ideal_actuator"
    # the sha256 of the first eight categories' points before the actuator's were added
    before = [(c.category, c.points) for c in cases()][:8]
    assert hashlib.sha256(json.dumps(before).encode()).hexdigest() == \
        "3549856de7aee73833471bae94a4d6ce37ca6d7066de686166271bdab3f0be01"


def test_a_user_controller_runs_through_the_actuator_on_both_paths(tmp_path):
    """The user's LQR (tests/user_controller) with lag and noise: as an FMU through the master and TorqueActuator.fmu,
    and as a Python class in the direct loop, the Supervisor's run with the same actuator to rounding."""
    from orchestrator.run import simulate
    from orchestrator.studies.benchmark import with_actuator

    from test_external_controller import _build_fmu, _gain, _python_controller

    scenario = with_actuator("fig4_04_1khz", 0.5).with_set(["actuator.T_tau=0.01", "actuator.sigma_tau=1.0",
                                                            "actuator.seed=2"])
    supervisor = simulate(scenario, direct=True)
    user_fmu = _build_fmu(tmp_path, _gain(scenario))
    python = f"{_python_controller(tmp_path, _gain(scenario))}:PythonLqr"
    for controller in (user_fmu, python):
        rows = simulate(scenario, controller=controller)
        for column in ("theta_b_deg", "theta_p_deg", "tau", "tau_ref"):
            assert np.max(np.abs(rows[column] - supervisor[column])) < 1e-9, (controller, column)
    assert np.abs(supervisor["tau"] - supervisor["tau_ref"]).max() > 0.5
