"""The sensors and the rate estimator (controller.sensors): pass-through, each error, Eq. 3.36-3.37,
the delay, the seed, the state."""

import math
import tomllib

import numpy as np
import pytest

from controller.sensors import DRIFT, GYRO, IMU, POT, SensorParams, Sensors, gaussian
from orchestrator.output.recording import SENSOR_COLUMNS
from orchestrator.studies.sensors_study import IDEAL, with_sensors

T = 1e-3


def _batch_rows(scenario):
    """The direct simulation's rows through the batch engine (the same to the last bit, test below)."""
    from orchestrator.engines.batch import simulate_batch

    return simulate_batch([scenario.to_setup()], traces=True)[1][0]


def _states(n, seed=1):
    rng = np.random.default_rng(seed)
    return rng.uniform(-0.5, 0.5, size=(n, 4))


def _run(params, xs):
    s = Sensors(params)
    return np.array([s.do_step(k * T, T, x) for k, x in enumerate(xs)])


def test_with_nothing_set_the_outputs_are_the_inputs_bit_for_bit():
    xs = _states(500)
    out = _run(SensorParams(), xs)
    assert np.array_equal(out, xs)
    assert SensorParams().passes_through and not SensorParams(imu_bias=1e-3).passes_through


def test_any_step_samples_at_the_instants_n_T_and_holds():
    s = Sensors(SensorParams(sample_period=2e-3))
    x1, x2 = (0.1, 0.2, 0.3, 0.4), (0.5, 0.6, 0.7, 0.8)
    assert s.do_step(0.0, 1e-3, x1) == x1      # sample 0 at t = 0
    assert s.do_step(1e-3, 1e-3, x2) == x1     # no instant in [1, 2) ms: held
    assert s.do_step(2e-3, 5e-3, x2) == x2     # instants 2, 4, 6 ms


def test_the_potentiometer_quantises_to_its_resolution_after_its_noise():
    q = math.radians(360.0 / 4096)
    xs = _states(2000)
    out = _run(SensorParams(pot_resolution=q), xs)
    np.testing.assert_allclose(out[:, 1] / q, np.round(out[:, 1] / q), atol=1e-9)
    assert np.abs(out[:, 1] - xs[:, 1]).max() <= q / 2 + 1e-15
    np.testing.assert_array_equal(out[:, 0], xs[:, 0])


@pytest.mark.parametrize("name, column", [("pot_noise", 1), ("imu_noise", 0)])
def test_white_noise_has_the_standard_deviation_asked_for(name, column):
    sigma, n = 1e-3, 20000
    xs = np.zeros((n, 4))
    out = _run(SensorParams(**{name: sigma}), xs)
    assert np.std(out[:, column]) == pytest.approx(sigma, rel=0.03)
    assert abs(np.mean(out[:, column])) < 3 * sigma / math.sqrt(n)
    assert abs(np.corrcoef(out[1:, column], out[:-1, column])[0, 1]) < 0.03, "white: no correlation"
    np.testing.assert_array_equal(out[:, 1 - column], 0.0)


def test_the_imu_bias_drifts_as_a_random_walk():
    drift, n = math.radians(0.1), 20000  # 0.1 °/√s
    out = _run(SensorParams(imu_bias=0.01, imu_drift=drift), np.zeros((n, 4)))
    steps = np.diff(out[:, 0])
    assert out[0, 0] == 0.01, "the walk starts at the bias"
    assert np.std(steps) == pytest.approx(drift * math.sqrt(T), rel=0.03)
    assert abs(np.corrcoef(steps[1:], steps[:-1])[0, 1]) < 0.03, "independent increments"


def test_eq_3_36_difference_without_filter_and_eq_3_37_low_pass():
    t = np.arange(300) * T
    xs = np.column_stack([0.2 * t, np.sin(5.0 * t), np.zeros_like(t), np.zeros_like(t)])
    raw = _run(SensorParams(rate_estimator="difference"), xs)
    np.testing.assert_array_equal(raw[1:, 3], np.diff(xs[:, 1]) / T)
    assert raw[0, 3] == 0.0, "no sample before the first"
    tf = 0.02
    filtered = _run(SensorParams(rate_estimator="difference", filter_time=tf), xs)
    a = math.exp(-T / tf)
    # the ramp's rate 0.2 through 1/(1 + T_f s) for a held input: y_k = a·y_(k-1) + (1 − a)·0.2 from sample 1
    y, ys = 0.0, [0.0]
    for _ in range(299):
        y = a * y + (1 - a) * 0.2
        ys.append(y)
    np.testing.assert_allclose(filtered[:, 2], ys, rtol=0, atol=1e-12)
    k63 = int(np.argmax(filtered[:, 2] >= 0.2 * (1 - math.exp(-1))))
    assert k63 * T == pytest.approx(tf, abs=2 * T), "time constant T_f"


def test_the_gyro_gives_the_bicycle_rate_with_its_noise_and_the_pendulum_rate_by_difference():
    xs = _states(4000)
    out = _run(SensorParams(rate_estimator="gyro", gyro_noise=0.01), xs)
    assert np.std(out[:, 2] - xs[:, 2]) == pytest.approx(0.01, rel=0.05)
    np.testing.assert_array_equal(out[1:, 3], np.diff(xs[:, 1]) / T)


def test_the_filtered_gyro_lags_the_bicycle_rate_as_the_difference_estimate_does():
    """gyro_filtered: the gyro's θ̇b through the same 1/(1 + T_f s) as θ̇p. On a ramp of both angles, its θ̇b
    is the difference estimate's one sample earlier (the difference has no rate before its second sample),
    to rounding, and the pendulum rate is the difference estimate's exactly."""
    n = 300
    t = np.arange(n) * T
    xs = np.column_stack([0.2 * t, -0.1 * t, np.full(n, 0.2), np.full(n, -0.1)])
    params = SensorParams(filter_time=0.01)
    difference = _run(params.with_(rate_estimator="difference"), xs)
    gyro = _run(params.with_(rate_estimator="gyro_filtered"), xs)
    np.testing.assert_allclose(gyro[:-1, 2], difference[1:, 2], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(gyro[:, 3], difference[:, 3])
    a = math.exp(-T / 0.01)
    assert gyro[0, 2] == pytest.approx((1 - a) * 0.2, rel=1e-12)   # the gyro has a rate at the first sample
    at_rest = np.zeros((4000, 4))
    noisy = _run(params.with_(rate_estimator="gyro_filtered", gyro_noise=0.01, seed=2), at_rest)
    unfiltered = _run(params.with_(rate_estimator="gyro", gyro_noise=0.01, seed=2), at_rest)
    # white noise through the low-pass: σ·√((1 − a)/(1 + a)), 0.0022 rad/s at T_f = 10 ms
    assert np.std(noisy[100:, 2]) == pytest.approx(0.01 * math.sqrt((1 - a) / (1 + a)), rel=0.1)
    assert np.std(unfiltered[:, 2]) == pytest.approx(0.01, rel=0.05)


def test_a_delay_of_d_samples_outputs_the_measurement_of_d_samples_earlier():
    xs = _states(100)
    out = _run(SensorParams(delay=3), xs)
    np.testing.assert_array_equal(out[3:], xs[:-3])
    np.testing.assert_array_equal(out[:3], np.repeat(xs[:1], 3, axis=0))


def test_the_seed_reproduces_the_noise_and_another_seed_changes_it():
    p = SensorParams(imu_noise=1e-3, pot_noise=1e-3, seed=7)
    xs = np.zeros((200, 4))
    assert np.array_equal(_run(p, xs), _run(p, xs))
    assert not np.array_equal(_run(p, xs), _run(p.with_(seed=8), xs))
    draws = {(c, n): gaussian(7, n, c) for c in (POT, IMU, DRIFT, GYRO) for n in range(3)}
    assert len(set(draws.values())) == len(draws), "channels and samples draw differently"
    many = np.array([gaussian(3, n, IMU) for n in range(50000)])
    assert abs(many.mean()) < 0.02 and many.std() == pytest.approx(1.0, abs=0.02)
    assert np.all(np.isfinite(many))


def test_state_round_trip_continues_bit_for_bit():
    p = SensorParams(imu_noise=1e-3, imu_drift=1e-3, pot_resolution=1e-4, rate_estimator="difference",
                     filter_time=0.01, delay=2, seed=5)
    xs = _states(60)
    a = Sensors(p)
    for k in range(30):
        a.do_step(k * T, T, xs[k])
    b = Sensors(p)
    b.set_state(a.get_state())
    for k in range(30, 60):
        assert a.do_step(k * T, T, xs[k]) == b.do_step(k * T, T, xs[k])
    with pytest.raises(ValueError, match="not a sensor state"):
        b.set_state(a.get_state()[:-1])


@pytest.mark.parametrize("change, message", [({"rate_estimator": "kalman"}, "rate_estimator must be one of"),
                                             ({"pot_noise": -1.0}, "pot_noise"), ({"delay": 1.5}, "integer"),
                                             ({"delay": 2000}, "delay")])
def test_bad_parameters_are_refused(change, message):
    with pytest.raises(ValueError, match=message):
        SensorParams(**change)


def test_a_step_over_too_many_samples_is_refused():
    with pytest.raises(ValueError, match="spans 100001 samples"):
        Sensors(SensorParams(sample_period=1e-6)).do_step(0.0, 0.100001, (0.0, 0.0, 0.0, 0.0))


def test_a_sensor_step_over_too_many_samples_is_refused_before_any_run():
    """The sensors' step of a setup is checked where the Supervisor's is (blocks.build), so the direct
    simulation and the batch engine refuse it alike, before running."""
    from dataclasses import replace

    from orchestrator.engines.batch import simulate_batch
    from orchestrator.engines.blocks import build

    setup = with_sensors("fig4_04_1khz", IDEAL, 0.4).to_setup()
    setup = replace(setup, sensors=replace(setup.sensors, sample_period=1e-6),
                    rates=replace(setup.rates, sensors=0.2))
    for run in (build, lambda s: simulate_batch([s])):
        with pytest.raises(ValueError, match="spans 200000 samples of 1e-06 s"):
            run(setup)


def test_the_fmu_with_ideal_sensors_passes_the_state_through_bit_for_bit(load):
    f = load("Sensors").init(IDEAL)
    names = ("theta_b", "theta_p", "omega_b", "omega_p")
    for k, x in enumerate(_states(200)):
        f.set(**dict(zip(names, x, strict=True)))
        assert f.step(k * T, T) == 0
        assert f.get(*(n + "_m" for n in names)) == tuple(x)


def test_the_fmu_measures_as_the_python_model_with_the_same_seed(load):
    """The FMU's start values (plausible sensors, seed 1) against controller.Sensors, to the bit."""
    from fmus.variables import STANDALONE_SENSORS

    f = load("Sensors").init()
    ref = Sensors(SensorParams().with_(**STANDALONE_SENSORS))
    names = ("theta_b", "theta_p", "omega_b", "omega_p")
    for k, x in enumerate(_states(300)):
        f.set(**dict(zip(names, x, strict=True)))
        assert f.step(k * T, T) == 0
        assert f.get(*(n + "_m" for n in names)) == ref.do_step(k * T, T, x)


@pytest.mark.parametrize("name", ["default", "fig4_30_1khz"])
def test_ideal_sensors_in_the_loop_change_no_number(name, fmu_dir):
    """The four-FMU (three-FMU) system with ideal sensors gives the run without them, to the last bit,
    in the direct simulation and through the FMUs."""
    from orchestrator.config.scenario import load_scenario
    from orchestrator.run import simulate

    stop = 0.5 if name == "default" else 1.5
    base = load_scenario(name)
    base.stop_time = stop
    sensed = with_sensors(name, IDEAL, stop)
    assert "sensors" in sensed.instances
    for kind in ({"direct": True}, {"fmu_dir": fmu_dir}):
        a, b = simulate(base, **kind), simulate(sensed, **kind)
        for column in a.dtype.names:
            # what the controller sees at the last row: the state, or the sensors' sample before it (no step
            # from the end)
            end = -1 if column in SENSOR_COLUMNS else None
            np.testing.assert_array_equal(a[column][:end], b[column][:end], err_msg=f"{kind} {column}")


def test_a_noisy_sensor_changes_the_run_alike_on_every_path(fmu_dir):
    """IMU noise (seeded): the FMUs give the direct simulation's run to 1e-9, the batch engine gives it to
    the bit, and it differs from the ideal one."""
    from orchestrator.engines.batch import simulate_batch
    from orchestrator.run import simulate

    scenario = with_sensors("fig4_30_1khz", dict(IDEAL, imu_noise=math.radians(0.05), seed=3), 0.5)
    direct, fmus = simulate(scenario, direct=True), simulate(scenario, fmu_dir=fmu_dir)
    batch = simulate_batch([scenario.to_setup()], traces=True)[1][0]
    for column in direct.dtype.names:
        np.testing.assert_allclose(fmus[column], direct[column], rtol=0, atol=1e-9, err_msg=column)
        np.testing.assert_array_equal(batch[column], direct[column], err_msg=column)
    ideal = simulate(with_sensors("fig4_30_1khz", IDEAL, 0.5), direct=True)
    assert np.abs(direct["tau"] - ideal["tau"]).max() > 0.1


def test_a_run_records_what_the_controller_sees(tmp_path):
    """The trace's *_m columns: the sensors' measured angles and estimated rates with the sensors (within a few
    noise σ of the state), the state itself without them; the CSV has them only for a system with sensors."""
    from orchestrator.cli import main
    from orchestrator.output.recording import read_result
    from orchestrator.run import simulate

    sigma_deg = 0.05
    scenario = with_sensors("fig4_30_1khz", dict(IDEAL, imu_noise=math.radians(sigma_deg), seed=3), 0.5)
    rows = simulate(scenario, direct=True)
    error = rows["theta_b_m_deg"] - rows["theta_b_deg"]
    assert 0.5 * sigma_deg < error[1:].std() < 1.5 * sigma_deg and np.abs(error).max() < 6 * sigma_deg
    plain = simulate(with_sensors("fig4_30_1khz", IDEAL, 0.5).with_set([]), direct=True)
    for seen, state in zip(SENSOR_COLUMNS, ("theta_b_deg", "theta_p_deg", "omega_b", "omega_p"), strict=True):
        np.testing.assert_array_equal(plain[seen], plain[state], err_msg=seen)
    for name, expected in (("default_sensors", set(SENSOR_COLUMNS)), ("default", set())):
        assert main(["run", name, "--direct", "--stop-time", "0.05", "--out", str(tmp_path), "--quiet"]) == 0
        assert set(read_result(tmp_path / f"{name}.csv").dtype.names) & set(SENSOR_COLUMNS) == expected, name


#: Sensor sets that use every part of the model, for the batch engine.
EVERY_ERROR = {
    "ideal": {},
    "difference": dict(pot_resolution=math.radians(340 / 4096), pot_noise=math.radians(0.02),
                       imu_noise=math.radians(0.02), imu_bias=math.radians(0.01), imu_drift=math.radians(0.002),
                       rate_estimator=1, filter_time=0.01, delay=3, seed=5),
    "gyro": dict(pot_noise=math.radians(0.02), imu_noise=math.radians(0.02), gyro_noise=0.003, rate_estimator=2,
                 filter_time=0.002, delay=1, seed=7),
    "gyro_filtered": dict(pot_resolution=math.radians(340 / 4096), imu_noise=math.radians(0.02), gyro_noise=0.003,
                          rate_estimator=3, filter_time=0.01, delay=2, seed=9),
}


@pytest.mark.parametrize("name, stop", [("default", 0.5), ("fig4_04_1khz", 1.0)])
@pytest.mark.parametrize("errors", list(EVERY_ERROR))
def test_the_batch_engine_measures_as_the_scalar_path_to_the_bit(name, stop, errors):
    """With the drive (default) and without it, every sensor error at once: the batch engine's trace and
    evaluation are those of the blocks stepped as objects (the classes the FMUs run), to the last bit."""
    from orchestrator.engines.batch import RESULT_FIELDS, simulate_batch
    from orchestrator.engines.blocks import build
    from orchestrator.engines.direct import run_blocks
    from orchestrator.studies.sweeps import evaluate

    scenario = with_sensors(name, dict(IDEAL, **EVERY_ERROR[errors]), stop)
    setup = scenario.to_setup()
    direct = run_blocks(build(setup), setup.disturbance)
    table, traces = simulate_batch([setup, setup], traces=True)
    for column in direct.dtype.names:
        np.testing.assert_array_equal(traces[1][column], direct[column], err_msg=column)
    numbers = evaluate(direct)
    for field in RESULT_FIELDS:
        assert table[field][0] == numbers[field] or math.isnan(numbers[field]) and math.isnan(table[field][0]), field


def test_a_constant_imu_bias_leaves_the_lqr_loop_leaning_as_the_linear_model_says():
    """θb_m = θb + b: the sampled LQR loop comes to rest where (A − BK)x = −BK·b·e1, at θb = 6.2·b,
    θp = −106·b (Eq. 3.28, 4.16); the study counts that as standing."""
    from controller import upright_lqr
    from orchestrator.studies.sensors_study import stays_up, study_scenario
    from plant import Acrobot, linearize_upright

    model = Acrobot()
    A, B = linearize_upright(model)
    K, _ = upright_lqr(model, 0.1, 1.0)
    rest = np.linalg.solve(A - B @ K, B @ K @ np.array([1.0, 0.0, 0.0, 0.0]))
    b = 0.05
    rows = _batch_rows(study_scenario(8.0).with_set([f"sensors.imu_bias_deg={b}"]))
    assert rows["theta_b_deg"][-1] == pytest.approx(rest[0] * b, rel=0.02)
    assert rows["theta_p_deg"][-1] == pytest.approx(rest[1] * b, rel=0.02)
    late = rows["time"] >= rows["time"][-1] - 0.5
    table = np.zeros(3, dtype=[("late_theta_b_deg", "f8"), ("late_theta_p_deg", "f8")])
    table[0] = (np.abs(rows["theta_b_deg"][late]).max(), np.abs(rows["theta_p_deg"][late]).max())
    table[1] = (30.0, 110.0)
    table[2] = (1.0, 60.0)
    assert list(stays_up(table)) == [True, False, False]


@pytest.mark.parametrize("strategy", [1, 5])
def test_imu_noise_reaches_the_torque_through_the_bicycle_gain(strategy):
    """Erratum 2 in torque: the PFL-LQR's 9180 is an acceleration gain [1/s²]; through the PFL torque
    (m̄22 = m22 − m12²/m11 = 0.108 kg m² upright) it is 992 N m/rad, like the LQR's 976 N m/rad. So 0.0063°
    of IMU noise gives about 0.11 N m of torque noise, and 1 N m takes 0.058°."""
    from controller import pfl_lqr, upright_lqr
    from orchestrator.studies.sensors_study import study_scenario
    from plant import Acrobot

    model = Acrobot()
    m11, m12, m22 = model.mass_terms(0.0)
    gain = (abs(upright_lqr(model, 0.1, 1.0)[0][0, 0]) if strategy == 1
            else abs(pfl_lqr(model, 1000.0, 1.0)[0][0, 0]) * (m22 - m12 * m12 / m11))
    scenario = study_scenario().with_set([f"controller.strategy={strategy}"])
    sigma = 0.0063
    noisy = _batch_rows(scenario.with_set([f"sensors.imu_noise_deg={sigma}", "sensors.seed=1"]))
    clean = _batch_rows(scenario)
    late = noisy["time"] > 3.0
    torque_noise = np.std(noisy["tau"][late] - clean["tau"][late])
    assert torque_noise == pytest.approx(gain * math.radians(sigma), rel=0.1)
    assert 0.09 < torque_noise < 0.13


def test_default_sensors_is_default_with_every_sensor_parameter_stated():
    """`default_sensors`: `default`'s plant, drive, controller, push and rates, the sensors between plant and
    controller with every parameter in the file, sampling with the controller; the study applies the same."""
    from orchestrator.config.scenario import SCENARIO_DIR, load_scenario
    from orchestrator.studies.sensors_study import SCENARIO_SENSORS, scenario_sensor_settings

    default, sensed = load_scenario("default"), load_scenario(SCENARIO_SENSORS)
    assert sensed.system == "motor_sensors"
    for instance in ("plant", "motor", "controller"):
        assert sensed.params[instance] == default.params[instance], instance
    assert sensed.disturbance == default.disturbance and sensed.stop_time == default.stop_time
    assert sensed.rates.sensors == sensed.rates.controller == sensed.params["sensors"]["sample_period"]
    written = tomllib.loads((SCENARIO_DIR / f"{SCENARIO_SENSORS}.toml").read_text())["sensors"]
    assert {k.removesuffix("_deg") for k in written} == {name for name, *_ in SensorParams.field_info()}
    setup = sensed.to_setup()
    assert not setup.sensors.passes_through
    assert with_sensors("default", IDEAL).with_set(scenario_sensor_settings()).to_setup().sensors == setup.sensors


def test_default_sensors_balances_through_the_push_for_every_seed():
    """The noise of `default_sensors` over 8 seeds (the study: 32): every run stays up through the push and
    ends within 0.1° of upright. With 0.05° of IMU noise instead of 0.02° some fall; a bias of −0.01°
    against the push fells most, +0.01° none (docs/sensors.md)."""
    from orchestrator.config.scenario import load_scenario
    from orchestrator.engines.batch import simulate_batch
    from orchestrator.studies.sensors_study import stays_up

    scenario = load_scenario("default_sensors")
    seeds = [scenario.with_set([f"sensors.seed={s}"]).to_setup() for s in range(1, 9)]
    table, _ = simulate_batch(seeds)
    assert list(table["status"]) == [0] * 8
    assert stays_up(table).all()
    assert np.abs(table["final_theta_b_deg"]).max() < 0.1
    def up(change):
        return stays_up(simulate_batch([scenario.with_set([f"sensors.seed={s}", change]).to_setup()
                                        for s in range(1, 9)])[0]).sum()

    assert 0 < up("sensors.imu_noise_deg=0.05") < 8
    assert up("sensors.imu_bias_deg=-0.01") < 4
    assert up("sensors.imu_bias_deg=0.01") == 8


@pytest.mark.slow
def test_default_sensors_balances_through_the_push_through_the_fmus(fmu_dir):
    """The whole 6 s of `default_sensors` through the four FMUs: the direct run's numbers to 1e-9."""
    from orchestrator.config.scenario import load_scenario
    from orchestrator.run import simulate

    scenario = load_scenario("default_sensors")
    fmus, direct = simulate(scenario, fmu_dir=fmu_dir), simulate(scenario, direct=True)
    for column in direct.dtype.names:
        np.testing.assert_allclose(fmus[column], direct[column], rtol=0, atol=1e-9, err_msg=column)


@pytest.mark.slow
def test_the_study_draws_its_figures_from_its_shipped_tables(tmp_path):
    """docs/sensors.md's figures come from the tables beside them: `--plot` redraws them from the CSVs."""
    import shutil
    from pathlib import Path

    from orchestrator.studies.sensors_study import main

    figures = Path(__file__).parents[1] / "docs" / "figures"
    for name in ("sensors_success.csv", "sensors_roa.csv", "sensors_roa_map.csv"):
        shutil.copy(figures / name, tmp_path / name)
    assert main(["--out-dir", str(tmp_path), "--plot"]) == 0
    for name in ("sensors_success.png", "sensors_roa.png", "sensors_roa_map.png"):
        assert (tmp_path / name).stat().st_size > 20_000, name
        assert (figures / name).is_file(), name
