"""The batch engine: many direct simulations in one loop of kernels, evaluated as they run.

Each trajectory is ``run_one``: sensors → controller → drive or torque actuator → plant on the base step,
each block at its own step, the disturbance pulse on the bicycle joint, over the models' kernels
(plant.kernels, motor.kernels, controller.laws, the sensors', the torque actuator's, the learned throw's
and the tracker's), which are the scalar classes' own arithmetic. ``simulate_direct`` runs its one
trajectory here too. Set-up (parameters, LQR designs, rates, the start) is the classes': ``blocks.build``
makes the blocks and their constants are packed, one record per trajectory.

The engine evaluates each run as ``sweeps.evaluate`` does, without keeping its trace; traces are
kept on request (``traces=True``). It runs on one core: Dask spreads the batches
(orchestrator.studies.sweeps). With numba installed it is numba's build (orchestrator.engines.jit: compiled once,
``prepare`` or ``python -m orchestrator.engines.batch``, and cached under the kernels' code); without it, the
same kernels run as Python, to the same bits.
"""

from __future__ import annotations

import math
import time

import numpy as np

from controller import STRATEGIES, laws, throw, tracking
from controller import sensors as sk
from controller.sampling import sample_range
from controller.supervisor import strategy_law
from controller.tracking import PLAN_COLUMNS
from motor import actuator as ak
from motor import kernels as mk
from plant import kernels as pk
from plant.kernel import kernel
from plant.limits import LIMIT_MODELS
from plant.simulator import BicyclePlant
from plant.tolerances import TIME_TOL

from ..evaluation import criterion as balance
from ..evaluation.criterion import CRITERION
from ..runtypes import RECORD_DTYPE, Setup
from . import jit
from .blocks import build

#: what a run's status means
STATUS_TEXT = {pk.OK: "ran to the end", pk.EVENTS: f"more than {pk.MAX_EVENTS_PER_SUBSTEP} limit events in one RK4 "
               "sub-step", pk.NONFINITE: "a non-finite torque or state"}
#: the numbers of a run: sweeps' own but its error flag (here the status)
RESULT_FIELDS = balance.FIELDS
N_RESULTS = len(RESULT_FIELDS)
#: per trajectory, integers: limit model, steps, block ratios, RK4 sub-steps, drive on/off, start on a limit,
#: sensors on/off and their ratio, the plan (its index in ``Batch.plans`` and its rows), the torque actuator on/off
(LM, N_STEPS, N_PLANT, N_MOTOR, N_CTRL, N_OUT, N_SUB, HAS_DRIVE, AT_B, AT_P, HAS_SENSORS, N_SENS, PLAN,
 PLAN_ROWS, HAS_ACTUATOR) = range(15)
#: per trajectory, reals: base step, RK4 sub-step, controller step, pulse, start state
(H, DT_SUB, H_CTRL, D_MAG, D_START, D_DUR, X0) = range(7)
RAD_TO_DEG = 180.0 / math.pi


def record_dtype(constants_type) -> np.dtype:
    """The structured dtype of a kernels' named tuple of floats: one field per name."""
    return np.dtype([(name, "f8") for name in constants_type._fields])


class Batch:
    """The packed numbers of N setups (one row each)."""

    def __init__(self, setups: list[Setup]):
        n = len(setups)
        self.n = n
        self.ints = np.zeros((n, HAS_ACTUATOR + 1), dtype=np.int64)
        self.reals = np.zeros((n, X0 + 4))
        self.plant = np.zeros(n, record_dtype(pk.PlantConstants))
        self.controller = np.zeros(n, record_dtype(laws.ControllerConstants))
        self.drive = np.zeros(n, record_dtype(mk.DriveConstants))
        self.drive_state = np.zeros((n, 7))
        self.sensors = np.zeros(n, record_dtype(sk.SensorConstants))
        self.actuator = np.zeros(n, record_dtype(ak.ActuatorConstants))
        self._plans: dict[int, tuple[int, np.ndarray]] = {}
        for i, setup in enumerate(setups):
            self._pack(i, setup)
        #: the optimal tracker's plans (controller.tracking.plan_table), padded to the longest
        rows = max([len(plan) for _, plan in self._plans.values()], default=0)
        self.plans = np.zeros((max(1, len(self._plans)), rows, PLAN_COLUMNS))
        for index, plan in self._plans.values():
            self.plans[index, :len(plan)] = plan
        self.rows = int(np.max(self.ints[:, N_STEPS] // self.ints[:, N_OUT] + 1)) if n else 0

    def _pack(self, i: int, setup: Setup) -> None:
        b = build(setup)
        h_plant, h_ctrl = b.n_plant * b.h, b.n_ctrl * b.h
        n_sub, dt = b.plant.substeps(h_plant)
        self.ints[i, :PLAN] = (LIMIT_MODELS[b.plant.limit_model], b.n_steps, b.n_plant, b.n_motor, b.n_ctrl,
                               b.n_out, n_sub, b.drive is not None, b.plant.at_limit_b, b.plant.at_limit_p,
                               b.sensors is not None, b.n_sens)
        d = setup.disturbance
        self.reals[i] = (b.h, dt, h_ctrl, d.magnitude, d.start, d.duration, *b.plant.x)
        self.plant[i] = b.plant.constants
        self.controller[i] = b.controller.constants
        plan = b.controller.plan
        index, _ = self._plans.setdefault(id(plan), (len(self._plans), plan))
        self.ints[i, PLAN], self.ints[i, PLAN_ROWS] = index, len(plan)
        if b.drive is not None:
            self.drive[i] = b.drive.step_constants(b.n_motor * b.h)
            self.drive_state[i] = b.drive.step_state()
        if b.sensors is not None:
            self.sensors[i] = b.sensors.constants
        if b.actuator is not None:
            self.ints[i, HAS_ACTUATOR] = 1
            self.actuator[i] = b.actuator.step_constants(b.n_motor * b.h)

    def row(self, i: int) -> tuple:
        """The arguments of ``run_one`` for trajectory i as Python numbers and named tuples (the uncompiled
        engine's, which runs fastest on them)."""
        return (tuple(self.ints[i].tolist()), tuple(self.reals[i].tolist()),
                pk.PlantConstants(*self.plant[i].tolist()), laws.ControllerConstants(*self.controller[i].tolist()),
                mk.DriveConstants(*self.drive[i].tolist()), tuple(self.drive_state[i].tolist()),
                sk.SensorConstants(*self.sensors[i].tolist()), ak.ActuatorConstants(*self.actuator[i].tolist()),
                self.plan(i))

    def plan(self, i: int) -> np.ndarray:
        """Trajectory i's plan (no rows for a strategy without one)."""
        return self.plans[self.ints[i, PLAN], :self.ints[i, PLAN_ROWS]]


@kernel
def _record(trace, r, t, x, tau, tau_ref, tau_d, mode, at_b, at_p, i_a, v_a, seen):
    trace[r, 0], trace[r, 1], trace[r, 2] = t, x[0] * RAD_TO_DEG, x[1] * RAD_TO_DEG
    trace[r, 3], trace[r, 4] = x[2], x[3]
    trace[r, 5], trace[r, 6], trace[r, 7], trace[r, 8] = tau, tau_ref, tau_d, mode
    trace[r, 9], trace[r, 10], trace[r, 11], trace[r, 12] = at_b, at_p, i_a, v_a
    trace[r, 13], trace[r, 14] = seen[0] * RAD_TO_DEG, seen[1] * RAD_TO_DEG
    trace[r, 15], trace[r, 16] = seen[2], seen[3]


@kernel
def run_one(I, X, P, C, D, ds, S, A, plan, criterion, result, trace, keep, written):
    """One trajectory: sensors → controller → drive or torque actuator → plant on the base step, each block at its
    own step (the order of direct.run_blocks and of the master). Writes its evaluation into ``result``, its rows into
    ``trace`` (with ``keep``) and their count into ``written[0]`` as it goes; returns the status."""
    lm, n_steps, n_plant, n_motor, n_ctrl, n_out, n_sub = I[LM], I[N_STEPS], I[N_PLANT], I[N_MOTOR], I[N_CTRL], \
        I[N_OUT], I[N_SUB]
    has_drive, has_sensors, n_sens = I[HAS_DRIVE] != 0, I[HAS_SENSORS] != 0, I[N_SENS]
    has_actuator, lag = I[HAS_ACTUATOR] != 0, 0.0
    at_b, at_p = I[AT_B], I[AT_P]
    h, dt, h_ctrl = X[H], X[DT_SUB], X[H_CTRL]
    x = (X[X0], X[X0 + 1], X[X0 + 2], X[X0 + 3])
    drive = (int(ds[0]), ds[1], ds[2], ds[3], ds[4], ds[5], ds[6])
    tau = tau_ref = i_a = v_a = 0.0
    mode, engaged, n_next = 0, False, 0
    r, status = 0, pk.OK
    ev = balance.start()
    late_from = balance.late_from(((n_steps // n_out) * n_out) * h, criterion)   # the rows of the last window
    x_sampled, steady_control = x, False
    sensed, ring = sk.initial_state(S), np.zeros((int(S.delay) + 1, 4))
    memory = _strategy_memory(C)
    n_sens_next = 0
    seen = x
    pulse_end = X[D_START] + X[D_DUR] - TIME_TOL if X[D_DUR] > 0.0 and X[D_MAG] != 0.0 else -math.inf
    can_rest = not has_drive and not has_sensors and not has_actuator and not memory.size   # no state but the links'
    for k in range(n_steps + 1):
        t = k * h
        if not has_sensors:   # the controller sees the state (recorded at every row, the last one too)
            seen = x
        if k < n_steps:
            if has_sensors and k % n_sens == 0:
                sensed, n_sens_next = _sense(S, t, n_sens * h, n_sens_next, x, sensed, ring)
                seen = sensed[0]
            if k % n_ctrl == 0:
                engaged_before = engaged
                tau, tau_ref, mode, engaged, n_next, sampled = _control(C, memory, plan, t, h_ctrl, seen, n_next,
                                                                        tau, tau_ref, mode, engaged)
                if math.isnan(tau_ref):
                    status = pk.NONFINITE
                    break
                if sampled:
                    x_sampled, steady_control = x, engaged == engaged_before
            if not has_actuator and not has_drive:
                tau = tau_ref
            elif k % n_motor == 0:
                lag, drive, tau, i_a, v_a = _actuate(A, D, has_actuator, lag, drive, tau_ref, t, n_motor * h, x[3])
        tau_d = _push(X, t)
        if k % n_out == 0:
            if keep:
                _record(trace, r, t, x, tau, tau_ref, tau_d, mode, at_b, at_p, i_a, v_a, seen)
            ev = balance.observe(ev, t, x[0] * RAD_TO_DEG, x[1] * RAD_TO_DEG, x[2], x[3], tau, i_a, late_from,
                                 criterion)
            r += 1
            written[0] = r
        if k < n_steps and k % n_plant == 0:
            if not math.isfinite(tau):
                status = pk.NONFINITE
                break
            x_before, at_before = x, (at_b, at_p)
            status, x, at_b, at_p = pk.step(P, lm, x, at_b, at_p, n_sub, dt, tau, tau_d)
            if status != pk.OK:
                break
            if can_rest and steady_control and t >= pulse_end and x == x_before and x == x_sampled \
                    and (at_b, at_p) == at_before:
                # a fixed point: the links rest (on their limits) under a torque that the same state gives
                # again (a law without memory), so every later step repeats this one exactly
                ev = _rest_to_the_end(ev, r, n_steps, n_out, h, x, tau, tau_ref, mode, at_b, at_p, i_a, v_a,
                                      late_from, criterion, trace, keep, written)
                break
    if status == pk.OK:
        balance.verdict(ev, criterion, result)
    else:   # a run the models stopped: not balanced, no numbers
        result[0] = 0
        result[1:] = math.nan
    return status


@kernel
def _push(X, t):
    """The push on the bicycle joint over the plant step from t [N m]."""
    return X[D_MAG] if X[D_DUR] > 0.0 and X[D_START] - TIME_TOL <= t < X[D_START] + X[D_DUR] - TIME_TOL else 0.0


@kernel
def _strategy_memory(C):
    """The memory of a strategy that has one (the learned throw's, the tracker's), reset; empty for the others."""
    memory = np.zeros(throw.STATE_LENGTH if C.strategy == laws.LEARNED_THROW else
                      tracking.STATE_LENGTH if C.strategy == laws.OPTIMAL_TRACKING else 0)
    if C.strategy == laws.LEARNED_THROW:
        throw.reset(C, memory)
    elif C.strategy == laws.OPTIMAL_TRACKING:
        tracking.reset(memory)
    return memory


@kernel
def _sense(S, t, h_sens, n_next, x, sensed, ring):
    """The sensors' samples in the step from t: (their state after the last, the next sample)."""
    n_first, n_end = sample_range(S.sample_period, t, h_sens, n_next)
    for n in range(n_first, n_end):
        sensed = sk.measure(S, n, x, sensed, ring)
    return sensed, max(n_next, n_end)


@kernel
def _actuate(A, D, has_actuator, lag, drive, tau_ref, t, h_motor, omega_p):
    """One step of the torque actuator (``has_actuator``) or of the drive: (lag, drive state, tau, i_a, v_a; 0 A and
    0 V without the drive)."""
    if has_actuator:
        lag, tau = ak.respond(A, lag, tau_ref, t, h_motor)
        return lag, drive, tau, 0.0, 0.0
    drive = mk.step(D, drive, tau_ref, omega_p)
    return lag, drive, mk.torque(D, drive[2], drive[6]), drive[2], drive[1]


@kernel
def _control(C, memory, plan, t, h_ctrl, seen, n_next, tau, tau_ref, mode, engaged):
    """The controller's samples in the step from t (``sample_range``), each the strategy's law and the torque
    limit, up to a non-finite torque: (tau, tau_ref, mode, engaged, the next sample, whether any was taken)."""
    n_first, n_end = sample_range(C.sample_period, t, h_ctrl, n_next)
    for n in range(n_first, n_end):
        tau, mode, engaged = strategy_law(C, memory, plan, n * C.sample_period, seen, engaged)
        tau_ref = laws.limited(C, tau)
        if math.isnan(tau_ref):
            break
    return tau, tau_ref, mode, engaged, max(n_next, n_end), n_end > n_first


@kernel
def _rest_to_the_end(ev, r, n_steps, n_out, h, x, tau, tau_ref, mode, at_b, at_p, i_a, v_a, late_from, criterion,
                     trace, keep, written):
    """The rows from row r to the end, all equal to this one at rest, observed as one row, the last one (late) and
    kept with ``keep``; the evaluation so far."""
    rows_end = n_steps // n_out + 1
    if r < rows_end:
        ev = balance.observe(ev, ((rows_end - 1) * n_out) * h, x[0] * RAD_TO_DEG, x[1] * RAD_TO_DEG,
                             x[2], x[3], tau, i_a, late_from, criterion)
        if keep:
            for j in range(r, rows_end):
                _record(trace, j, (j * n_out) * h, x, tau, tau_ref, 0.0, mode, at_b, at_p, i_a, v_a, x)
        written[0] = rows_end
    return ev


@kernel
def run_all(ints, reals, plant, controller, drive, drive_state, sensors, actuator, plans, criterion, results, status,
            rows, traces, keep):
    """``run_one`` for every trajectory, on the packed arrays (the compiled engine's entry)."""
    for i in range(ints.shape[0]):
        status[i] = run_one(ints[i], reals[i], plant[i], controller[i], drive[i], drive_state[i], sensors[i],
                            actuator[i], plans[ints[i, PLAN], :ints[i, PLAN_ROWS]], criterion, results[i],
                            traces[i if keep else 0], keep, rows[i:i + 1])


#: The strategies the batch engine runs: every one.
STRATEGIES_COMPILED = tuple(STRATEGIES)
#: whether the engine's first call in this process has compiled or loaded it
_ready = False


def prepare(announce=print) -> None:
    """Compile the engine (or load its cached build) now, saying so when it compiles: the first use in a
    process, before any Dask worker starts. Without numba, nothing to do."""
    global _ready
    if _ready or not jit.available():
        _ready = True
        return
    function = jit.compiled(run_all)
    if not jit.cached(function):
        announce("compiling the batch engine, once: about a minute")
    simulate_batch([Setup(stop_time=1e-3)], compiled=True)
    _ready = True


def simulate_batch(setups: list[Setup], traces: bool = False, compiled: bool | None = None):
    """Run the setups; returns (results, traces).

    results: a structured array, one row per setup, of ``RESULT_FIELDS`` (``sweeps.evaluate``'s
    numbers, peak_i_a NaN without a drive) and ``status`` (0 ran to the end; 1 more limit events in a
    sub-step than the plant allows, 2 a non-finite torque or state: the errors the scalar path raises; its numbers are
    then NaN and balanced 0). traces: with ``traces``, a list of RECORD_DTYPE arrays (the rows
    ``simulate_direct`` returns; up to the error for a run that stopped), else None. ``compiled``: numba's
    build (the default when numba is installed) or the same kernels as Python, to the same bits.
    """
    batch = Batch(setups)
    n = batch.n
    results = np.zeros((n, len(RESULT_FIELDS)))
    status = np.zeros(n, dtype=np.int64)
    rows = np.zeros(n, dtype=np.int64)
    kept = np.zeros((n if traces else 1, batch.rows if traces else 1, len(RECORD_DTYPE.names)))
    if compiled is None:
        compiled = jit.available()
    if compiled:
        if n:
            jit.compiled(run_all)(batch.ints, batch.reals, batch.plant, batch.controller, batch.drive,
                                  batch.drive_state, batch.sensors, batch.actuator, batch.plans, CRITERION, results,
                                  status, rows, kept, traces)
    else:
        for i in range(n):
            trace = kept[i if traces else 0]
            try:
                status[i] = run_one(*batch.row(i), CRITERION, results[i], trace, traces, rows[i:i + 1])
            except ArithmeticError:     # Python's float division by zero: numba's build gives a non-finite number
                status[i] = pk.NONFINITE
                results[i, 0], results[i, 1:] = 0, math.nan
    table = np.zeros(n, dtype=[(f, "i4" if f == "balanced" else "f8") for f in RESULT_FIELDS] + [("status", "i4")])
    for j, f in enumerate(RESULT_FIELDS):
        table[f] = results[:, j]
    table["status"] = status
    table["peak_i_a"][batch.ints[:, HAS_DRIVE] == 0] = math.nan   # no drive, no current
    if not traces:
        return table, None
    out = []
    for i in range(n):
        rec = np.zeros(rows[i], dtype=RECORD_DTYPE)
        for j, name in enumerate(RECORD_DTYPE.names):
            rec[name] = kept[i, :rows[i], j]
        out.append(rec)
    return table, out


def main() -> int:
    """Compile the engine and the compiled plant's step (or load them from their caches) and say how long it
    took."""
    t0 = time.perf_counter()
    prepare()
    print(f"batch engine ready in {time.perf_counter() - t0:.1f} s")
    if jit.available():
        t0 = time.perf_counter()
        BicyclePlant(compiled=True).step(1e-3, 0.0)
        print(f"compiled plant ready in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
