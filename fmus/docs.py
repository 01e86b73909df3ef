"""Generate docs/fmus.md, the FMUs' variable tables and how to use them (``python -m fmus.docs``)."""

from __future__ import annotations

import math
import sys

from .build import ROOT

DOC = ROOT / "docs" / "fmus.md"

_USAGE = """\
## Using the FMUs in other tools

Build them with `acrobike build-fmus [--out DIR]` or `make fmus` (default `build/fmus/`). They are
FMI 2.0 co-simulation FMUs: pythonfmu 0.7 builds them (its `Fmi2Slave`, variables and model
description), and this project's export library (see below) is their binary. The binary runs the
slave in the host's Python interpreter, or starts one if the host has none; that Python must be
the 3.11 the library was compiled against, with numpy and scipy (hence `needsExecutionTool="true"`).
pythonfmu itself need not be installed: each FMU carries its runtime modules, which it imports under
its own private name (`<private package>.pythonfmu`), never as the top-level `pythonfmu`, so FMUs
of different builds and the host's own pythonfmu never meet. Linux x86-64 only (`binaries/linux64`).
The FMU bytes, and so their GUIDs, depend only on the sources and the versions in
`resources/acrobike_build.json`, not on where the checkout lives (the library is compiled with
`-ffile-prefix-map`).

**Connecting them.** The thesis's closed loop is

| from | to |
|---|---|
| `Supervisor.tau_ref` | `DCMotorDrive.tau_ref` (or `BicycleAcrobot.tau` for an ideal actuator) |
| `DCMotorDrive.tau` | `BicycleAcrobot.tau` |
| `BicycleAcrobot.omega_p` | `DCMotorDrive.omega_p` |
| `BicycleAcrobot.theta_b`, `theta_p`, `omega_b`, `omega_p` | the `Supervisor` inputs of the same names |

With the sensors between plant and Supervisor, the plant's four states go to the `Sensors` inputs of
the same names, and `Sensors.theta_b_m`, `theta_p_m`, `omega_b_m`, `omega_p_m` to the `Supervisor`
inputs `theta_b` … `omega_p` (the systems `ideal_sensors` and `motor_sensors`).

No output depends directly on an input, so any coupling order works; each output is the FMU's
value after its last doStep. The Supervisor designs its LQR gains at exitInitializationMode from
its own plant-model parameters (`m_b` … `gear_ratio`, the plant's names: give it the plant's
values) with scipy's Riccati solver, unless `design_K` / `design_K_pfl` are false; `K_active_i`
and `K_pfl_active_i` show the gains in use. "No LQR hand-over" is `balance = false`, a torque
limit is `limit_torque = true` with `tau_max`. To model the motor's rotor in the plant, set the
plant's `J_rotor` to the drive's `J_rotor` and its `gear_ratio` to the drive's `R`.

**Communication steps.** `canHandleVariableCommunicationStepSize` is true, and each step may differ:

| FMU | step h |
|---|---|
| BicycleAcrobot | any h > 0: ceil(h/max_substep) RK4 sub-steps, at most 100000 per doStep |
| DCMotorDrive | an integer multiple (at most 100000) or an integer fraction of `T_s`, or their sum m·`T_s` + `T_s`/k (1.5e-4 s = `T_s` + `T_s`/2, taken as those two steps), each within a relative 1e-9; a step shorter than 1 ns (`TIME_TOL`) is held; any other h is refused with fmi2Discard |
| Supervisor | any h > 0: it samples at every instant n·sample_period in [t, t+h), at most 100000, with the inputs held over the step, and holds the last sample's torque |
| Sensors | any h > 0: it measures at every instant n·sample_period in [t, t+h), at most 100000, and holds the last measurement |

So `fmpy.simulate_fmu` with its defaults (an output interval of 64·stepSize here) runs each FMU to
its DefaultExperiment stop time.

*A rounding residue is held, not integrated.* A host that adds up its steps (OMSimulator: 60,000
steps of 0.1 ms reach 5.999999999999355 s) steps the remaining 6.45e-13 s to reach 6 s. Every FMU
takes a step shorter than `TIME_TOL` = 1 ns: the plant integrates it (one RK4 sub-step), the
Supervisor and Sensors sample if an instant n·sample_period falls in it, and the drive holds it: its
time becomes the host's, its state and outputs do not change, and its next sample comes T_s after
the previous one (an error of at most 1 ns in the drive's sample instants, which carry no absolute
time). A longer step off the drive's grid (2.3e-9 s, 1.37e-4 s) is still refused.

*The stop time.* With stopTimeDefined, fmi2DoStep to a time past fmi2SetupExperiment's stopTime
(by more than 1 ns, or 64 ulp of the stop time) returns fmi2Error and logs `fmi2DoStep: the step from
t = 0.01 s by 0.001 s ends past the stop time 0.01 s of fmi2SetupExperiment`; a stop time before the
start time is refused there.

**Calling sequence.** The FMI 2.0 co-simulation state machine is enforced: instantiated →
(setupExperiment, enterInitializationMode) → initialization mode → (exitInitializationMode) →
step mode → (terminate) → terminated; fmi2Reset returns to instantiated from any state. The
library holds one table of the states each call is allowed in (the masks of the Reference-FMUs'
`fmi2Functions.c`, `MASK_fmi2GetReal` etc., i.e. the FMI 2.0 state table) and checks it on entry to
every call; a call outside its states returns fmi2Error and logs "fmi2DoStep is not allowed in
terminated (FMI 2.0 state machine)":

| call | allowed in |
|---|---|
| fmi2SetupExperiment, fmi2EnterInitializationMode | instantiated |
| fmi2ExitInitializationMode | initialization mode |
| fmi2DoStep, fmi2Terminate | step mode |
| fmi2GetReal/Integer/Boolean/String, fmi2GetDirectionalDerivative | initialization mode, step mode, terminated |
| fmi2SetReal/Integer/Boolean/String, fmi2SetRealInputDerivatives | instantiated, initialization mode, step mode |
| fmi2GetStatus, fmi2GetReal/Integer/Boolean/StringStatus, fmi2GetRealOutputDerivatives | step mode, terminated |
| fmi2CancelStep | none (only while an asynchronous doStep is pending, which never happens here) |
| fmi2Reset, fmi2SetDebugLogging, fmi2FreeInstance, the FMU state calls | every state |

So no value can be read before fmi2EnterInitializationMode (the calculated parameters and the
outputs of the start values are readable in initialization mode), and fmi2Terminate from
initialization mode is refused. A discarded doStep leaves the instance in step mode (FMI 2.0's
stepFailed, where only the status, get, terminate, reset and state calls are allowed, is not kept
apart), so a host may retry with another step. The FMU does not implement the Reference-FMUs'
error state. Parameters (all `fixed`) may be set while instantiated or in initialization
mode, inputs until terminate. fmi2GetFMUstate, fmi2SetFMUstate,
fmi2FreeFMUstate and the (de)serialisation work in every state after instantiation, as the FMI 2.0
state table allows; setting a state puts the instance in the FMI state it was taken in (as the
Reference-FMUs do): a state taken before exitInitializationMode holds the parameter values and no
model, one taken while stepping holds the model, so that fmusim's `--initial-fmu-state-file` can
instantiate, set it and step on without initialising.

**Status inquiries**, answered as the Reference-FMUs answer them:

| call | answer |
|---|---|
| fmi2GetRealStatus(fmi2LastSuccessfulTime) | fmi2OK, the time the FMU has reached (after a discarded doStep: the start of that step) |
| fmi2GetBooleanStatus(fmi2Terminated) | fmi2OK, false until fmi2Terminate (a refused step never ends the simulation) |
| fmi2GetStatus(fmi2DoStepStatus), fmi2PendingStatus, any other kind | fmi2Discard, value untouched, logged `fmi2GetStatus(fmi2DoStepStatus): no such status here (fmi2DoStep never returns fmi2Pending)` |

A host that asks after a discarded step (fmusim does) gets the FMU's time and goes on; fmusim then
retries the same step, so a step size the FMU refuses for good makes it loop: choose one the table
above allows.

**Concurrent first use.** Threads may instantiate at the same moment, also as the first FMI call in
a process and across different FMUs: the library starts the interpreter once (a mutex per library
and an flock on libpython's file across the FMUs' libraries), and the slave script runs once per
process under a per-module lock that every FMU library shares (the module `_acrobike_fmu_locks`);
a thread that arrives while another executes the script waits for it. Before, a C host crashed in 6
of 6 such runs and fmpy hosts got an instance in one thread of four. An instance from another
unzipped copy of an FMU whose script is already loaded puts that copy's folders first on the private
packages' search paths, so an import made later still works after the first copy is deleted (as
fmpy's `simulate_fmu` deletes its copy).

**What a refusal returns and logs.** The message names the variable, its value reference and the
value.

| case | status | logged (example) |
|---|---|---|
| unknown value reference | fmi2Error | `fmi2GetReal: value reference 999 does not exist in BicycleAcrobot (valid: 0..28)` |
| wrong type | fmi2Error | `fmi2GetReal: value reference 6 (at_limit_b) is Integer, not Real: use fmi2Get/SetInteger` |
| setting an output or calculated parameter | fmi2Error | `fmi2SetReal: value reference 2 (theta_b) is an output and cannot be set` |
| a fixed parameter after exitInitializationMode | fmi2Error | `fmi2SetReal: value reference 10 (m_p) is a fixed parameter: set it before fmi2ExitInitializationMode` |
| a parameter outside its declared min/max | fmi2Error, value not taken | `fmi2SetReal: value reference 24 (max_substep) = 1e-300 is outside its bounds [1e-07, 0.1]` |
| parameters that do not fit together | fmi2Error from exitInitializationMode; the FMU stays in initialization mode, so the host may correct them and call it again | `fmi2ExitInitializationMode: invalid parameters: initial state theta_b0 = 1.0 rad lies beyond its limit ±0.5236 rad; ...` |
| non-finite input, step size ≤ 0, a step not starting at the FMU's time, a drive step that does not fit `T_s`, too many sub-steps | fmi2Discard, state unchanged | `doStep refused at t = 0.0 s: input tau must be finite, got nan` |
| a step that would make an output non-finite | fmi2Discard, state unchanged | `doStep discarded at t = 0.001 s, h = 0.0001 s: output tau would be -inf; ...` |
| state bytes of another FMU, truncated, altered or not a state | fmi2Error, state unchanged | `fmi2DeSerializeFMUstate: not a state of this FMU: it belongs to 'Supervisor', this is 'BicycleAcrobot'` |
| GUID not this FMU's (checked at every instantiation against `resources/guid.txt`) | fmi2Instantiate returns NULL | `fmi2Instantiate: GUID ... does not match this FMU's ...` |
| GUID NULL or empty | fmi2Instantiate returns NULL | `fmi2Instantiate: fmuGUID is empty; pass the guid of modelDescription.xml` |
| fmuResourceLocation not a folder, or without `guid.txt` | fmi2Instantiate returns NULL | `fmi2Instantiate: fmuResourceLocation file:///x/resources is not a folder (No such file or directory)` |
| a step past stopTime | fmi2Error | see "The stop time" above |
| an Integer value outside fmi2Integer's 32 bits (no variable can hold one through the FMI calls: a guard) | fmi2Error, not a truncated number | `fmi2GetInteger: value reference 23 = 2147483648 does not fit in fmi2Integer (-2147483648..2147483647)` |
| SIGINT (Ctrl-C) arriving during a call | fmi2Error; the interrupt is handed back to the host's Python, which raises KeyboardInterrupt once the call returns | `fmi2DoStep: interrupted (SIGINT) inside the FMU; the call had no effect` |
| an exception in the model code (a defect) | doStep: fmi2Discard with the traceback; other calls: fmi2Error | `fmi2GetReal: ZeroDivisionError: ...` |
| a call after the host's Python began to shut down | fmi2Error (fmi2Terminate and fmi2FreeInstance: OK, nothing done) | `fmi2DoStep: the host's Python interpreter is shutting down` |

No call ever returns fmi2Fatal; after any refusal the instance stays usable.

**Logging.** Refusals are logged with the status returned (`logStatusError`, `logStatusDiscard`).
Warnings, discards and errors always reach the logger the instance was created with,
whatever `loggingOn` says; other messages only with logging on (and, after fmi2SetDebugLogging
with categories, only those categories). Each instance logs to its own callbacks. A message is
passed fully formatted as the format string with every `%` doubled, so a logger that formats it
prints it unchanged and one that cannot read variadic arguments (a Python ctypes callback) still
gets the text. Note for fmpy users: `fmpy.logging.addLoggerProxy`, which fmpy's own
`instantiate()` uses by default, keeps one process-wide logger, so with several instances every
message goes to the callbacks registered last (and to freed memory once they are gone). Pass
each instance callbacks without the proxy, as `fmus.host.make_callbacks` does.

**FMU state** is a byte string in a fixed, versioned layout: `ACROBIKE`, format version (u16, now 2),
model identifier and GUID (u16 length + UTF-8 each), the FMI state it was taken in (u8: instantiated,
initialization, step, terminated), time, the parameter and input values in valueReference order and
the model's state (u32 count + float64 each; none before initialisation ends), then a CRC-32. Restoring
checks all of it before anything changes; nothing is ever unpickled. Round trips are
bit-identical, and a state restores into any instance of the same FMU file.

**Python hosts** (fmpy, libcosimpy, …) need numpy and scipy in the host's interpreter. Nothing
needs to be called at exit; the process may exit with instances alive. With fmpy, for example:

```python
from fmus import Fmu   # a thin wrapper around fmpy.fmi2.FMU2Slave
plant = Fmu("build/fmus/BicycleAcrobot.fmu", "plant").init({"theta_p0": 0.5, "limit_model": 2})
plant.set(tau=1.0)
status = plant.step(0.0, 1e-3)   # 0 OK, 2 Discard (the message is in plant.log)
print(plant.get("theta_b", "theta_p"))
plant.close()
```

libcosim (`libcosimpy`) keeps time in integer nanoseconds and steps by
h = t(k+1) − t(k) with t(k) = k·ns/10⁹; the results agree with fmpy to rounding (bit for bit
when fmpy is stepped with the same times). Per-FMU step sizes need an SSP file with
`osp:StepSizeHint`.

**fmpy's `simulate_ssp`** runs the `.ssp` that `acrobike run` leaves, push included (the push is
the plant's `disturbance_*` parameters in the file), once two things of fmpy 0.3.x are handled:
- It ignores the file's ParameterBindings. `orchestrator.ssp.fmpy_parameter_set(path)` turns them
  into the `parameter_set=` it does apply.
- It sets a Boolean to `value != 0.0`, so an SSV `"false"` becomes true; the helper's values are
  Python bools.

Our system files list only connected inputs: `fmpy.ssp.ssd.get_connections` wires an input
connector without a connection to the source of the input listed before it (a loop variable left
over; FMPy issue #690, open), so a `tau_d` connector in the file would receive the drive's torque
and double the torque on the bicycle. That, not the coupling, made simulate_ssp fall to −30° on `default` and
`fig4_04_1khz`. simulate_ssp steps every FMU at one step size, Jacobi fashion, from connectors that
start at 0, and its row k holds the values after the step from t_k. With
`simulate_ssp(path, stop_time=T, step_size=1e-4, parameter_set=fmpy_parameter_set(path))`,
`default` stays within 0.02° (θb) and 0.24° (θp) of our master over its 6 s and balances through
the push (θb minimum −3.66°, master −3.65°).

libcosim runs the same file with its bindings and stays within 0.3° of the master
(`tests/test_libcosim_ssp.py`).

**OMSimulator** (OpenModelica) does not load the `.ssp`: its SSP import rejects the
`ssd:Annotations` (`osp:StepSizeHint`) inside a component and wants its own system-type annotation.
So `acrobike run` (`orchestrator.ssp.make_ssp`) writes beside `NAME.ssp` a script `NAME_omsimulator.py`
that builds the same system through OMSimulator's Python API (`from OMSimulator import OMSimulator`):
it unpacks the FMUs of `NAME.ssp` into `NAME_omsimulator/`, adds a weakly coupled system
(`oms_system_wc`) with one sub-model per component, the `.ssp`'s connections, its stop time and, as
the one fixed step of every FMU, its base step (`osp:FixedStepAlgorithm baseStepSize`; the
per-component steps are listed in the script's `STEPS`, OMSimulator's weakly coupled master has no
per-FMU step), sets the ParameterBindings after `instantiate`, and runs initialize, simulate,
terminate, delete, stopping at the first status worse than warning; results go to
`NAME_omsimulator.csv` (or the file given as its argument). Run it with OMSimulator's Python package
importable and the FMUs' environment: `env $(acrobike host-env) python3 NAME_omsimulator.py`.
The script was written against OMSimulator's documented API (its Python wrapper's `newModel`,
`addSystem`, `addSubModel`, `addConnection`, `setReal`/`setInteger`/`setBoolean`, `setFixedStepSize`,
`setStopTime`, `setResultFile`, `instantiate` … `delete`) and has **not been run in OMSimulator
here** (OMSimulator is not installed in this environment). `tests/test_omsimulator_script.py` checks
what can be checked without it: the script compiles, and run against a fake `OMSimulator` module that
records the calls it adds exactly the `.ssp`'s FMUs (the same bytes), connections and parameters (in
their FMI types), the base step and the stop time, in that calling order, and stops with the status
of a failing call.

**Non-Python hosts** (C, Java, OMSimulator, …): the FMU binary is not linked against libpython,
and an interpreter it starts does not know the virtual environment. Run the host with the two
lines that

```
acrobike host-env
```

prints for this installation (`LD_PRELOAD=…/libpython3.11.so…` and `PYTHONPATH=…/site-packages`),
e.g. `env $(acrobike host-env) ./my_host`. That Python must have been built with
`--enable-shared`. `fmus/examples/chost.c` is a minimal C host calling only standard FMI
functions (the tests compile and run it). The interpreter is started without signal handlers
(SIGINT stays the host's) and is never finalised.

**fmusim** (the Modelica Reference-FMUs' C host, v0.0.39, in `tests/hosts/fmusim`; `make fmusim`
builds `build/fmusim/fmusim` and installs the libxml2, minizip and zlib headers it needs) runs each
FMU with `env $(acrobike host-env) build/fmusim/fmusim --interface-type cs X.fmu`: with its defaults,
`--output-interval 1.5e-4` for the drive, `--start-value`, `--log-fmi-calls`, `--stop-time` with
`--set-stop-time`, and `--initial-fmu-state-file` / `--final-fmu-state-file` with `--start-time` at the
state's time, it exits 0 with the numbers of the "Run alone" tables and of fmpy
(`tests/test_fmusim.py`). fmusim passes the state itself to fmi2FreeFMUstate instead of its address
(its `FMIUtil.c`); the library recognises that, frees the state and logs the warning `fmi2FreeFMUstate:
got an FMU state instead of the address of one; freed it` (status fmi2OK, since fmusim stops at any
other).

## The export library

`fmus/csrc/fmi2_slave.c` implements the FMI 2.0 co-simulation API for any pythonfmu `Fmi2Slave`
class; `make fmus` compiles it with the system C compiler against the running Python's headers
(`fmus/library.py`) and puts it into each FMU as `binaries/linux64/<modelIdentifier>.so`, in place
of pythonfmu's. It replaces pythonfmu 0.7's C++ library because these failures come from that
library and cannot be fixed from the slave's Python code:

- **Exit.** pythonfmu keeps the interpreter in a static `std::shared_ptr`; at process exit its
  destructor frees the control block, and the library's unload destructor
  (`finalizePythonInterpreter`) releases it again, a double free ("corrupted double-linked list",
  rc 134). The first-loaded library can never be unloaded (it has `STB_GNU_UNIQUE` symbols), so a
  host that does not call the non-standard `finalizePythonInterpreter` always takes that path.
  Here: no static destructors, no interpreter shutdown, the library is marked `nodelete`.
- **Python exceptions.** pythonfmu turns any exception (an unknown value reference, a wrong type,
  a KeyboardInterrupt) into fmi2Fatal after releasing the slave, its class and its log queue
  without clearing the pointers, so the next call after a garbage collection uses freed objects
  (SIGSEGV). A KeyboardInterrupt is swallowed. Here: an exception is fmi2Error with its message;
  the interrupt is handed back to the host.
- **Status.** pythonfmu's Python side can only produce fmi2OK or fmi2Fatal; refusing a call with
  fmi2Error needs the library.
- **Memory.** pythonfmu re-executes the slave script at every instantiation and keeps every
  resulting class alive, and adds the resources folder to `sys.path` each time: +16 to +27 kB per
  instantiate/free cycle. Here: the script runs once per process, `sys.path` is not touched.
- **Formatting.** pythonfmu passes the message as the logger's format string, so a `%` in it is
  read as a conversion.

The slave's state was pickled (`fmus/_runtime/slave.py`); that was this project's own code,
fixed there. Messages routed to the wrong instance came from fmpy's logger proxy (above), not
from pythonfmu.
"""


#: What each FMU shows when a host runs it alone from its start values under its DefaultExperiment
#: (``fmpy.simulate_fmu(path)``): the outputs and times tabulated, and what they show.
STANDALONE = {
    "BicycleAcrobot": (("theta_b", "theta_p", "omega_b", "at_limit_b", "at_limit_p"),
                       (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 1.0),
                       "Released 5° off upright (`theta_b0`) with no torque, the bicycle falls and the free "
                       "pendulum swings the other way; by 0.5 s both rest on their stops (+30°, −110°)."),
    "DCMotorDrive": (("tau", "i_a", "v_a"), (0.0, 5e-4, 1e-3, 1.5e-3, 2e-3, 3e-3, 5e-3, 1e-2),
                     "A 5 N m step of `tau_ref` with the pendulum at rest: the current loop brings the torque "
                     "to 5 N m in about 1.5 ms, overshoots by about 5 % and settles within 5 ms."),
    "Sensors": (("theta_b_m", "theta_p_m", "omega_b_m", "omega_p_m"), (0.0, 1e-3, 2e-3, 5e-3, 0.01, 0.05, 0.1),
                "The plant held at rest at (0.5°, 1°), measured by the start values' plausible sensors: the "
                "potentiometer's 0.083° steps and noise, the IMU's 0.05° noise and drifting bias, and rates "
                "by difference (Eq. 3.36) through a 5 ms low-pass (Eq. 3.37), which turn the angles' noise "
                "into rate errors of up to about 0.25 rad/s. With every noise, bias and drift 0, rate_estimator 0 and no delay it "
                "passes the state through."),
    "Supervisor": (("tau_ref", "mode"), (0.0, 1e-3, 0.1),
                   "Inputs held at the default scenario's state (0.5°, 1°, at rest), inside the LQR region: "
                   "from the first sample it is in mode 3 (LQR) with the torque −K·x. The Supervisor acts "
                   "only in a loop; run alone it holds its output for the state it is given."),
}


def _plant_alone(start, h, n):
    from plant import BicyclePlant
    from plant.fmu_values import from_fmu_values

    values = from_fmu_values(start)
    plant = BicyclePlant(values.params, values.limit_model, values.max_substep)
    plant.reset(*values.x0)
    for k in range(n + 1):
        yield {"theta_b": plant.x[0], "theta_p": plant.x[1], "omega_b": plant.x[2],
               "at_limit_b": plant.at_limit_b, "at_limit_p": plant.at_limit_p}
        if k < n:
            plant.step(h, start["tau"], start["tau_d"])


def _drive_alone(start, h, n):
    from motor import DCMotorDrive
    from motor.fmu_values import from_fmu_values

    drive = DCMotorDrive(from_fmu_values(start))
    for k in range(n + 1):
        yield {"tau": drive.tau, "i_a": drive.i_a, "v_a": drive.v_a}
        if k < n:
            drive.step(h, start["tau_ref"], start["omega_p"])


def _supervisor_alone(start, h, n):
    from controller import Supervisor
    from controller.fmu_values import from_fmu_values
    from controller.sampling import STATE_NAMES

    sup = Supervisor(*from_fmu_values(start))
    x = tuple(start[name] for name in STATE_NAMES)
    for k in range(n + 1):
        yield {"tau_ref": sup.tau_ref, "mode": sup.mode}
        if k < n:
            sup.do_step(k * h, h, x)


def _sensors_alone(start, h, n):
    from controller import Sensors
    from controller.fmu_values import sensor_params_from_fmu_values
    from controller.sampling import STATE_NAMES

    sensors = Sensors(sensor_params_from_fmu_values(start))
    x = tuple(start[name] for name in STATE_NAMES)
    names = ("theta_b_m", "theta_p_m", "omega_b_m", "omega_p_m")
    for k in range(n + 1):
        yield dict(zip(names, sensors.outputs, strict=True))
        if k < n:
            sensors.do_step(k * h, h, x)


_ALONE = {"BicycleAcrobot": _plant_alone, "DCMotorDrive": _drive_alone, "Supervisor": _supervisor_alone,
          "Sensors": _sensors_alone}


def standalone_run(name: str) -> list[tuple[float, dict]]:
    """(t, outputs) at the times of STANDALONE for FMU ``name`` run alone from its start values over
    its DefaultExperiment, computed with the Python models the FMU wraps, built from the start values
    by the FMU's own mapping (``*.fmu_values``; the tests check that the FMUs give the same numbers
    under fmpy.simulate_fmu)."""
    from .variables import all_specs

    spec = all_specs()[name]
    start = {v["name"]: v["start"] for v in spec.variables}
    h, stop = spec.default_experiment["stepSize"], spec.default_experiment["stopTime"]
    names, times, _ = STANDALONE[name]
    wanted = {round(t / h): t for t in times}
    return [(wanted[k], {n: values[n] for n in names})
            for k, values in enumerate(_ALONE[name](start, h, round(stop / h))) if k in wanted]


def _standalone_section(name: str) -> list[str]:
    from .variables import all_specs

    spec = all_specs()[name]
    names, _, text = STANDALONE[name]
    units = {v["name"]: v["unit"] for v in spec.variables}
    experiment = spec.default_experiment
    out = [f"**Run alone** (`fmpy.simulate_fmu` with its defaults: {experiment['stopTime']:g} s in steps of "
           f"{experiment['stepSize']:g} s). {text}", ""]
    header = ["t [s]"]
    for n in names:
        header.append(f"{n} [deg]" if units[n] == "rad" else (f"{n} [{units[n]}]" if units[n] else n))
    out += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for t, values in standalone_run(name):
        cells = [f"{t:g}"]
        for n in names:
            v = values[n]
            cells.append(f"{math.degrees(v):.2f}" if units[n] == "rad" else (f"{v:.4g}" if units[n] else str(v)))
        out.append("| " + " | ".join(cells) + " |")
    return [*out, ""]


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _number(x) -> str:
    return f"{x:.6g}" if isinstance(x, float) else str(x)


def _start(v) -> str:
    s = v["start"]
    if s is None:
        return "calculated" if v["causality"] in ("output", "calculatedParameter") else ""
    if isinstance(s, bool):
        return "true" if s else "false"
    if isinstance(s, float):
        return f"{s:.6g}"
    return str(s)


def render() -> str:
    """The text of docs/fmus.md."""
    from .variables import all_specs

    out = ["# The FMUs", "",
           "Generated by `python -m fmus.docs` from the FMU variable tables (`fmus/variables.py`, built from the "
           "parameter classes' field metadata); do not edit by hand. The parameters are also the names a scenario "
           "file and `acrobike run --set` take (angles also as `*_deg`); a value outside [min, max] is refused "
           "there, in the direct simulation and by the FMU.", "",
           "| FMU | wraps | default step |", "|---|---|---|"]
    specs = all_specs()
    for s in specs.values():
        out.append(f"| `{s.name}.fmu` | {_cell(s.description)} | {s.default_experiment['stepSize']:g} s |")
    out += ["", "Each FMU carries the packages of its model and runs their kernels (`plant/kernels.py`, "
            "`motor/kernels.py`, `controller/laws.py` and the sensors', the learned throw's and the tracker's) as "
            "plain Python, without numba: the arithmetic the direct simulation and the batch engine compile, so an "
            "FMU's numbers are theirs.", ""]
    for s in specs.values():
        out += [f"## {s.name}.fmu", "", _cell(s.description) + ".", ""]
        out += [f"{note}" for note in s.notes]
        if s.notes:
            out.append("")
        out += _standalone_section(s.name)
        out += ["| variable | causality | type | unit | start | min | max | description |",
                "|---|---|---|---|---|---|---|---|"]
        for v in s.variables:
            unit = v["unit"] or ("-1/0/+1" if v.get("min") == -1 else "")
            lo, hi = (_number(v[k]) if k in v else "" for k in ("min", "max"))
            out.append(f"| `{v['name']}` | {v['causality']} | {v['type']} | {_cell(unit)} | {_start(v)} | {lo} | {hi} "
                       "| "
                       f"{_cell(v['description'])} |")
        out.append("")
    out.append(_USAGE)
    return "\n".join(out)


def main() -> int:
    """Write docs/fmus.md; exit code 0."""
    DOC.write_text(render(), encoding="utf-8")
    print(DOC)
    return 0


if __name__ == "__main__":
    sys.exit(main())
