"""The variables of the five FMUs, generated from the params classes' field metadata.

Each FMU is described by an ``FmuSpec``: its variables (name, type, causality, variability,
start, unit, description, min/max for every parameter, and for every output where the slave reads
it on the object the FMU wraps) in valueReference order, the packages it bundles, its default
experiment and its ModelStructure dependencies. Each output is declared here only. The build,
the slaves (which get the table as a literal, and check every value set against it),
docs/fmus.md and the orchestrator's ``--set`` checks all use these tables. Each parameter is
declared once: the physical ones in the parameter classes' field metadata (unit, description,
source, bounds), the FMU-only ones (options, initial state, sub-step) here, with the bounds
their model code defines.
"""

from __future__ import annotations

import inspect
import math
import re
from dataclasses import dataclass, field, fields

from controller import (
    BOOLEAN_FIELDS,
    MODE_BALANCE,
    MODE_SWING_UP_1,
    MODE_SWING_UP_2,
    PFL_INERTIAS,
    PLANT_MODEL_FIELDS,
    RATE_ESTIMATORS,
    STRATEGIES,
    U0_MODES,
    ControllerParams,
    SensorParams,
)
from controller.fmu_values import GAINS, START_GAINS
from motor import CONTROL_MODES, DCMotorDrive, MotorParams
from motor.actuator import ActuatorParams
from motor.fmu_values import NOT_EXPOSED as MOTOR_NOT_EXPOSED
from plant import LIMIT_MODELS, BicyclePlant, PlantParams
from plant.fmu_values import PUSH
from plant.simulator import MAX_SUBSTEP_BOUNDS, MAX_SUBSTEPS_PER_STEP

#: Bounds of the initial state parameters theta_b0, theta_p0 [rad] and omega_b0, omega_p0 [rad/s].
ANGLE0_BOUNDS = (-2 * math.pi, 2 * math.pi)
RATE0_BOUNDS = (-100.0, 100.0)
#: The plant's push on the bicycle joint (plant.Pulse, thesis Sec. 4.3.2), added to the input tau_d:
#: Pulse field -> (unit, description, bounds); a scenario's [disturbance] section sets them.
DISTURBANCE_PARAMETERS = {
    "magnitude": ("N.m", "push on the bicycle (ground) joint, added to tau_d from disturbance_start "
                  "for disturbance_duration (Sec. 4.3.2)", (-1e4, 1e4)),
    "start": ("s", "time the push begins; a doStep across it is split there", (0.0, 1e9)),
    "duration": ("s", "length of the push, 0: none; a doStep across its end is split there", (0.0, 1e9)),
}
#: Start values that show each FMU's behaviour when a host runs it alone under its DefaultExperiment
#: (docs/fmus.md): the plant released 5° off upright, the drive given a 5 N m step, the Supervisor the
#: default scenario's initial state (0.5°, 1°) inside the LQR region.
STANDALONE_THETA_B0 = math.radians(5.0)
STANDALONE_TAU_REF = 5.0
STANDALONE_STATE = {"theta_b": math.radians(0.5), "theta_p": math.radians(1.0), "omega_b": 0.0, "omega_p": 0.0}
#: The Sensors FMU's start values where they differ from SensorParams' (which measure ideally): a
#: plausible set, so that the FMU run alone shows measurement. Our assumptions, the thesis names no
#: parts: a 12-bit converter over a 340° potentiometer, 0.05° of IMU roll noise, a slow drift, the
#: difference estimate of Eq. 3.36 through a 5 ms low-pass (Eq. 3.37).
STANDALONE_SENSORS = {"pot_resolution": math.radians(340.0 / 4096), "pot_noise": math.radians(0.02),
                      "imu_noise": math.radians(0.05), "imu_drift": math.radians(0.01),
                      "rate_estimator": "difference", "filter_time": 5e-3, "seed": 1}
#: The TorqueActuator FMU's start values where they differ from ActuatorParams' (τ = τ_ref): so that the FMU
#: run alone shows a response, a 5 ms lag and 0.2 N m of noise drawn every 1 ms (our choice).
STANDALONE_ACTUATOR = {"T_tau": 5e-3, "sigma_tau": 0.2, "seed": 1}
#: Bounds of the Supervisor's K_1..K_4 and K_pfl_1..K_pfl_4.
GAIN_BOUNDS = (-1e9, 1e9)

#: Field metadata units -> FMI unit names.
_UNIT_ALIASES = {"": "1", "-": "1", "N m": "N.m", "kg m^2": "kg.m2", "kg m2": "kg.m2", "V s": "V.s",
                 "Vs": "V.s", "N m s": "N.m.s"}


def fmi_unit(unit: str) -> str:
    """The FMI unit name of a field-metadata unit string."""
    return _UNIT_ALIASES.get(unit.strip(), unit.strip())


@dataclass
class FmuSpec:
    """One FMU: its variables in valueReference order, bundled packages, default experiment and dependencies."""

    name: str
    description: str
    packages: tuple[str, ...]
    model_module: str
    variables: list[dict] = field(default_factory=list)
    default_experiment: dict = field(default_factory=dict)
    output_dependencies: dict[str, list[str]] = field(default_factory=dict)
    initial_dependencies: dict[str, list[str] | None] = field(default_factory=dict)

    def add(self, name, type_, causality, variability, start, unit, description, bounds=None, read=None):
        """Add a variable; a parameter needs bounds (min, max) unless it is a Boolean.

        Parameters
        ----------
        name : str
        type_ : str
            Real, Integer or Boolean.
        causality, variability : str
            As FMI 2.0 names them.
        start : Any
            The start value, None for a calculated one.
        unit : str or None
            The FMI unit of a Real.
        description : str
        bounds : tuple, optional
            (min, max).
        read : tuple, optional
            An output's place on the object the FMU wraps, ``(attribute,)`` or ``(attribute, index)``
            (fmus/_runtime/outputs.py); default ``(name,)``, the attribute of the output's name.
        """
        v = {"name": name, "type": type_, "causality": causality, "variability": variability, "start": start,
             "unit": unit if type_ == "Real" else None, "description": description}
        if causality == "output":
            v["read"] = read if read is not None else (name,)
        elif read is not None:
            raise ValueError(f"{self.name}.{name}: only an output is read from the model")
        if bounds is not None:
            v["min"], v["max"] = bounds
        elif causality == "parameter" and type_ != "Boolean":
            raise ValueError(f"{self.name}.{name}: a parameter needs its bounds")
        if type_ == "Real" and v["start"] is not None:
            v["start"] = float(v["start"])
        self.variables.append(v)

    def names(self, causality: str) -> list[str]:
        """The names of the variables of one causality, in valueReference order."""
        return [v["name"] for v in self.variables if v["causality"] == causality]


def _param_text(description: str, source: str) -> str:
    return f"{description} ({source})" if source else description


def _doc(obj) -> tuple[str, str]:
    """(description, unit) from a docstring that ends in '[unit]'."""
    text = " ".join(inspect.getdoc(obj).split())
    m = re.search(r"\[([^\]]+)\]\.?$", text)
    unit = fmi_unit(m.group(1)) if m else "1"
    desc = text[: m.start()].strip() if m else text
    return desc.rstrip(" ."), unit


def _options(mapping: dict[str, int]) -> str:
    return ", ".join(f"{code} {name}" for name, code in sorted(mapping.items(), key=lambda kv: kv[1]))


def plant_spec() -> FmuSpec:
    """BicycleAcrobot.fmu: PlantParams' fields, limit model, sub-step, initial state and push."""
    s = FmuSpec("BicycleAcrobot", "Bicycle Acrobot with angular limitation (thesis ch. 3), plant.BicyclePlant",
                ("plant",), "plant_model",
                default_experiment=dict(startTime=0.0, stopTime=1.0, stepSize=1e-3))
    s.add("tau", "Real", "input", "continuous", 0.0, "N.m", "actuator torque on the pendulum joint, held over the step")
    s.add("tau_d", "Real", "input", "continuous", 0.0, "N.m",
          "disturbance torque on the bicycle (ground) joint, held over the step")
    s.add("theta_b", "Real", "output", "continuous", None, "rad", "bicycle tilt from upright, after the step",
          read=("x", 0))
    s.add("theta_p", "Real", "output", "continuous", None, "rad",
          "pendulum angle relative to the frame, after the step", read=("x", 1))
    s.add("omega_b", "Real", "output", "continuous", None, "rad/s", "bicycle tilt rate, after the step",
          read=("x", 2))
    s.add("omega_p", "Real", "output", "continuous", None, "rad/s",
          "pendulum rate relative to the frame, after the step", read=("x", 3))
    s.add("at_limit_b", "Integer", "output", "discrete", None, None, _doc(BicyclePlant.at_limit_b)[0], (-1, 1))
    s.add("at_limit_p", "Integer", "output", "discrete", None, None, _doc(BicyclePlant.at_limit_p)[0], (-1, 1))
    desc, unit = _doc(BicyclePlant.energy)
    s.add("energy", "Real", "output", "continuous", None, unit, desc)
    for name, default, unit, description, source, lo, hi in PlantParams.field_info():
        s.add(name, "Real", "parameter", "fixed", default, fmi_unit(unit), _param_text(description, source), (lo, hi))
    s.add("limit_model", "Integer", "parameter", "fixed", LIMIT_MODELS["thesis"], None,
          f"angular limit model: {_options(LIMIT_MODELS)} (plant.limits)",
          (min(LIMIT_MODELS.values()), max(LIMIT_MODELS.values())))
    max_substep = inspect.signature(BicyclePlant).parameters["max_substep"].default
    s.add("max_substep", "Real", "parameter", "fixed", max_substep, "s",
          "longest internal RK4 sub-step; a communication step h is split into ceil(h/max_substep) equal "
          f"sub-steps, at most {MAX_SUBSTEPS_PER_STEP} per doStep", MAX_SUBSTEP_BOUNDS)
    for name, start, unit, text, bounds in (
            ("theta_b0", STANDALONE_THETA_B0, "rad", "initial bicycle tilt (start: 5°, so that the plant run alone "
             "falls to its stops)", ANGLE0_BOUNDS),
            ("theta_p0", 0.0, "rad", "initial pendulum angle", ANGLE0_BOUNDS),
            ("omega_b0", 0.0, "rad/s", "initial bicycle tilt rate", RATE0_BOUNDS),
            ("omega_p0", 0.0, "rad/s", "initial pendulum rate", RATE0_BOUNDS)):
        s.add(name, "Real", "parameter", "fixed", start, unit,
              f"{text}; a link placed on its limit starts resting there", bounds)
    for name, field_name in PUSH.items():
        unit, text, bounds = DISTURBANCE_PARAMETERS[field_name]
        s.add(name, "Real", "parameter", "fixed", 0.0, unit, text, bounds)
    # added last, so that the value references before it stay as they were
    s.add("compiled", "Boolean", "parameter", "fixed", False, None,
          "true: step with numba's build of the plant's kernels (plant.compiler), the same numbers to the bit and "
          "about ten times faster; needs numba in the host's Python (else the plant steps as Python and logs why); "
          "the first use in a process loads the build from ~/.cache/acrobike/numba, or builds it in about 7 s")
    params = s.names("parameter")
    s.output_dependencies = {n: [] for n in s.names("output")}
    s.initial_dependencies = {n: params for n in s.names("output")}
    return s


def motor_spec() -> FmuSpec:
    """DCMotorDrive.fmu: MotorParams' fields, the control mode and the calculated motor constants."""
    s = FmuSpec("DCMotorDrive",
                "Converter, DC motor, gear and current controller (thesis Sec. 2.4-2.5), motor.DCMotorDrive",
                ("plant", "motor"), "motor_model",
                default_experiment=dict(startTime=0.0, stopTime=0.01, stepSize=MotorParams().T_s))
    s.add("tau_ref", "Real", "input", "continuous", STANDALONE_TAU_REF, "N.m",
          "torque reference at the pendulum, held over the step (start: a 5 N m step, the drive's response "
          "when run alone)")
    s.add("omega_p", "Real", "input", "continuous", 0.0, "rad/s",
          "pendulum speed relative to the frame, held over the step (the motor turns at R*omega_p); "
          "its value at exitInitializationMode sets the initial converter voltage")
    for name, attr in (("tau", DCMotorDrive.tau), ("i_a", DCMotorDrive.i_a), ("v_a", DCMotorDrive.v_a),
                       ("omega_m", DCMotorDrive.omega_m)):
        desc, unit = _doc(attr)
        s.add(name, "Real", "output", "continuous", None, unit, f"{desc}, after the step")
    defaults = MotorParams()
    for f in fields(MotorParams):
        meta = f.metadata
        if f.name in MOTOR_NOT_EXPOSED:
            continue
        if f.name == "control_mode":
            s.add("control_mode", "Integer", "parameter", "fixed", CONTROL_MODES[defaults.control_mode], None,
                  f"control mode: {_options(CONTROL_MODES)}; {meta['description']} ({meta['source']})",
                  (min(CONTROL_MODES.values()), max(CONTROL_MODES.values())))
        elif f.name == "feed_forward":
            s.add("feed_forward", "Boolean", "parameter", "fixed", defaults.feed_forward, None,
                  _param_text(meta["description"], meta["source"]))
        elif f.name == "I_max":
            s.add("I_max", "Real", "parameter", "fixed", defaults.I_max, fmi_unit(meta["unit"]),
                  f"armature current limit, default 3*I_an ({meta['source']})", (meta["min"], meta["max"]))
        else:
            s.add(f.name, "Real", "parameter", "fixed", getattr(defaults, f.name), fmi_unit(meta["unit"]),
                  _param_text(meta["description"], meta["source"]), (meta["min"], meta["max"]))
    desc, unit = _doc(MotorParams.reflected_inertia)
    s.add("reflected_inertia", "Real", "calculatedParameter", "fixed", None, unit,
          "rotor inertia seen at the pendulum, J_rotor*R^2; this FMU does not model it. To model the rotor "
          "in the plant, set the plant's J_rotor to this FMU's J_rotor and its gear_ratio to R")
    for name in ("R_a", "phi_m", "k", "K_p", "T_i"):
        desc, unit = _doc(getattr(MotorParams, name))
        s.add(name, "Real", "calculatedParameter", "fixed", None, unit, desc)
    data = ["V_an", "N_n", "N_0", "I_an", "I_0"]
    s.output_dependencies = {n: [] for n in s.names("output")}
    everything = s.names("parameter") + ["omega_p"]
    s.initial_dependencies = {n: everything for n in s.names("output")}
    s.initial_dependencies.update({
        "reflected_inertia": ["J_rotor", "R"], "R_a": data, "phi_m": data, "k": data + ["tau_n"],
        "K_p": data + ["L_a", "f_pwm", "T_s"], "T_i": data + ["L_a"]})
    return s


def supervisor_spec() -> FmuSpec:
    """Supervisor.fmu: ControllerParams' fields, the gains and the controller's plant model."""
    defaults = ControllerParams()
    s = FmuSpec("Supervisor", "Swing-up and LQR balance supervisor (thesis ch. 4), controller.Supervisor",
                ("plant", "controller"), "supervisor_model",
                default_experiment=dict(startTime=0.0, stopTime=0.1, stepSize=defaults.sample_period))
    for name, unit, text in (("theta_b", "rad", "measured bicycle tilt"), ("theta_p", "rad", "measured pendulum angle"),
                             ("omega_b", "rad/s", "measured bicycle tilt rate"),
                             ("omega_p", "rad/s", "measured pendulum rate")):
        s.add(name, "Real", "input", "continuous", STANDALONE_STATE[name], unit,
              f"{text}, sampled at the sample instants n*sample_period (start: the default scenario's state)")
    s.add("tau_ref", "Real", "output", "discrete", None, "N.m",
          "torque reference at the pendulum, computed at the last sample instant and held")
    s.add("mode", "Integer", "output", "discrete", None, None,
          f"active law: 0 before the first sample, {MODE_SWING_UP_1} swing-up (law 1), "
          f"{MODE_SWING_UP_2} Lai's law 2, {MODE_BALANCE} LQR balance", (0, MODE_BALANCE))
    s.add("strategy", "Integer", "parameter", "fixed", STRATEGIES[defaults.strategy], None,
          f"control strategy: {_options(STRATEGIES)} (ch. 4)", (min(STRATEGIES.values()), max(STRATEGIES.values())))
    _add_gains(s)
    _add_controller_fields(s)
    for name, default, unit, description, source, lo, hi in PlantParams.field_info():
        if name in PLANT_MODEL_FIELDS:
            s.add(name, "Real", "parameter", "fixed", default, fmi_unit(unit),
                  f"controller's plant model: {_param_text(description, source)}", (lo, hi))
    s.output_dependencies = {n: [] for n in s.names("output")}
    s.initial_dependencies = {n: [] for n in s.names("output")}
    model_and_weights = [n for n in s.names("parameter") if n in PLANT_MODEL_FIELDS]
    for prefix, q, r in (("K", "lqr_q", "lqr_r"), ("K_pfl", "pfl_lqr_q", "pfl_lqr_r")):
        deps = [f"design_{prefix}", *(f"{prefix}_{i}" for i in range(1, 5)), q, r, "lqr_discrete", "sample_period",
                *model_and_weights]
        s.initial_dependencies.update({f"{prefix}_active_{i}": deps for i in range(1, 5)})
    return s


def _add_gains(s: FmuSpec) -> None:
    """The LQR and PFL-LQR gains: whether each is designed in the FMU, the given values (start: the design for
    the default plant, ``START_GAINS``) and those in use."""
    states = ("theta_b", "theta_p", "omega_b", "omega_p")
    for prefix, field_name, units, law, weights in (
            ("K", "K", ("N.m/rad", "N.m/rad", "N.m.s/rad", "N.m.s/rad"), "LQR gain (tau = -K x, Eq. 4.12/4.16)",
             ("lqr_q", "lqr_r", "Eq. 4.14-4.16")),
            ("K_pfl", "K_pfl", ("1/s2", "1/s2", "1/s", "1/s"),
             "PFL-LQR gain (u = d2theta_p/dt2 = -K_pfl x, strategy 5)", ("pfl_lqr_q", "pfl_lqr_r", "Eq. 4.39-4.40"))):
        q, r, eqs = weights
        s.add(f"design_{prefix}", "Boolean", "parameter", "fixed", True, None,
              f"true: {prefix}_1..{prefix}_4 are designed at exitInitializationMode from this FMU's plant model "
              f"with Q = {q}*I, R = {r} ({eqs}), for the sampled loop with lqr_discrete; false: the given "
              f"{prefix}_1..{prefix}_4 are used")
        for i, (k, unit, x) in enumerate(zip(START_GAINS[field_name], units, states, strict=True), 1):
            s.add(f"{prefix}_{i}", "Real", "parameter", "fixed", k, unit,
                  f"{law} on {x}, used when design_{prefix} is false; start: the design for the default plant",
                  GAIN_BOUNDS)
        for i, (unit, x) in enumerate(zip(units, states, strict=True), 1):
            s.add(f"{prefix}_active_{i}", "Real", "calculatedParameter", "fixed", None, unit,
                  f"{law} on {x} in use: designed or given (design_{prefix})")


def _add_controller_fields(s: FmuSpec) -> None:
    """ControllerParams' fields but the strategy and the gains, options as their Integer codes."""
    for name, default, unit, description, source, lo, hi in ControllerParams.field_info():
        if name == "strategy" or name in GAINS:  # strategy above, the gains as design_<gain> and <gain>_i
            continue
        if name == "u0_mode":
            s.add("u0_mode", "Integer", "parameter", "fixed", U0_MODES[default], None,
                  f"PD reference input u0: {_options(U0_MODES)} ({source})",
                  (min(U0_MODES.values()), max(U0_MODES.values())))
        elif name == "pfl_inertia":
            s.add("pfl_inertia", "Integer", "parameter", "fixed", PFL_INERTIAS[default], None,
                  f"J_tot of the PFL torque (PFL PD and PFL-LQR): {_options(PFL_INERTIAS)} (the listings' "
                  "m_b*r_b^2 + m_p*l*sin(theta_p)^2, docs/errata.md item 5)",
                  (min(PFL_INERTIAS.values()), max(PFL_INERTIAS.values())))
        elif name in BOOLEAN_FIELDS:
            s.add(name, "Boolean", "parameter", "fixed", default, None, _param_text(description, source))
        else:
            s.add(name, "Real", "parameter", "fixed", default, fmi_unit(unit), _param_text(description, source),
                  (lo, hi))


def sensors_spec() -> FmuSpec:
    """Sensors.fmu: SensorParams' fields, the rate estimator as its Integer code."""
    defaults = SensorParams().with_(**STANDALONE_SENSORS)
    s = FmuSpec("Sensors", "Potentiometer, IMU and rate estimator (thesis Sec. 2.2, 3.9.4), controller.Sensors",
                ("plant", "controller"), "sensors_model",
                default_experiment=dict(startTime=0.0, stopTime=0.1, stepSize=defaults.sample_period))
    for name, unit, text in (("theta_b", "rad", "bicycle tilt"),
                             ("theta_p", "rad", "pendulum angle relative to the frame"),
                             ("omega_b", "rad/s", "bicycle tilt rate"), ("omega_p", "rad/s", "pendulum rate")):
        s.add(name, "Real", "input", "continuous", STANDALONE_STATE[name], unit,
              f"the plant's {text}, sampled at n*sample_period (start: the default scenario's state)")
    for index, (name, unit, text) in enumerate((("theta_b_m", "rad", "measured bicycle tilt (IMU roll)"),
                                                ("theta_p_m", "rad", "measured pendulum angle (potentiometer)"),
                                                ("omega_b_m", "rad/s", "estimated bicycle tilt rate"),
                                                ("omega_p_m", "rad/s", "estimated pendulum rate"))):
        s.add(name, "Real", "output", "discrete", None, unit, f"{text}, at the last sample instant (after the delay)",
              read=("outputs", index))
    for name, default, unit, description, source, lo, hi in SensorParams.field_info():
        default = getattr(defaults, name)
        if name == "rate_estimator":
            s.add(name, "Integer", "parameter", "fixed", RATE_ESTIMATORS[default], None,
                  f"rates: {_options(RATE_ESTIMATORS)} ({source})",
                  (min(RATE_ESTIMATORS.values()), max(RATE_ESTIMATORS.values())))
        else:
            _number(s, name, default, unit, _param_text(description, source), (lo, hi), name in ("delay", "seed"))
    s.output_dependencies = {n: [] for n in s.names("output")}
    s.initial_dependencies = {n: [] for n in s.names("output")}
    return s


def _number(s: FmuSpec, name: str, start, unit: str, description: str, bounds, integer: bool) -> None:
    """Add a fixed numeric parameter: an Integer (no unit) or a Real in ``unit`` (field metadata's)."""
    if integer:
        s.add(name, "Integer", "parameter", "fixed", start, None, description, bounds)
    else:
        s.add(name, "Real", "parameter", "fixed", start, fmi_unit(unit), description, bounds)


def actuator_spec() -> FmuSpec:
    """TorqueActuator.fmu: ActuatorParams' fields (start values ``STANDALONE_ACTUATOR``'s where given)."""
    defaults = ActuatorParams().with_(**STANDALONE_ACTUATOR)
    s = FmuSpec("TorqueActuator", "First-order torque response and torque noise of the ideal actuator, "
                "motor.actuator.TorqueActuator", ("plant", "motor", "controller"), "actuator_model",
                default_experiment=dict(startTime=0.0, stopTime=0.01, stepSize=1e-4))
    s.add("tau_ref", "Real", "input", "continuous", STANDALONE_TAU_REF, "N.m",
          "torque reference at the pendulum, held over the step (start: a 5 N m step)")
    s.add("tau", "Real", "output", "continuous", None, "N.m",
          "torque on the pendulum joint, held over the step: the lag's value at the step's end plus the "
          "noise draw of the last instant n*noise_period before it, after the step")
    s.add("tau_lag", "Real", "output", "continuous", None, "N.m",
          "the lag's value at the step's end: tau without the noise, after the step", read=("lag",))
    for name, _, unit, description, source, lo, hi in ActuatorParams.field_info():
        _number(s, name, getattr(defaults, name), unit, _param_text(description, source), (lo, hi), name == "seed")
    s.output_dependencies = {n: [] for n in s.names("output")}
    s.initial_dependencies = {n: [] for n in s.names("output")}
    return s


def all_specs() -> dict[str, FmuSpec]:
    """The five FmuSpecs by FMU name."""
    return {s.name: s for s in (plant_spec(), motor_spec(), supervisor_spec(), sensors_spec(), actuator_spec())}
