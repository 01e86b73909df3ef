"""One API for both paths: run a scenario directly (no FMI) or as a co-simulation of the FMUs."""

from __future__ import annotations

import dataclasses
import shutil
import tempfile
from pathlib import Path

import numpy as np

from fmus.build import DEFAULT_OUT as DEFAULT_FMU_DIR

from .config.scenario import Scenario
from .config.ssp import make_ssp
from .engines.direct import simulate_direct
from .engines.master import co_simulate


def simulate(scenario: Scenario, direct: bool = False, fmu_dir: Path = DEFAULT_FMU_DIR, progress=None,
             stop=None, ssp: Path | None = None, controller=None) -> np.ndarray:
    """Run a scenario, in-process or through the FMUs and the master.

    Parameters
    ----------
    scenario : Scenario
        From ``load_scenario``, changed with ``Scenario.with_set``.
    direct : bool
        True: the same models in-process (``direct.simulate_direct``), no FMI. False: the scenario's
        SSP system of the FMUs in ``fmu_dir``, stepped by ``master.co_simulate``.
    fmu_dir : Path
        Current FMUs (``acrobike build-fmus``); build/fmus in a checkout, the user's cache installed.
    progress : callable, optional
        Called with the fraction done (0..1) as the run goes.
    stop : callable, optional
        Called at each output instant; when it returns true the run ends with
        ``orchestrator.interrupt.Interrupted`` (the FMUs freed).
    ssp : Path, optional
        Through the FMUs: where to keep the run's system (.ssp: the SSD with the scenario's
        ParameterBindings and step sizes, and its FMUs), which libcosim also runs; written only
        when the run goes to its end. None: a temporary file.
    controller : str, Path or class, optional
        A controller of the user's in place of the Supervisor (orchestrator.external): an FMI 2.0
        co-simulation FMU (a path ending in .fmu), which runs through the master in a watched child process
        (``isolated.co_simulate_isolated``), whatever ``direct`` says; or a Python controller (a class with
        ``reset`` and ``step``, or ``"FILE.py:Class"``), which runs in-process on the direct loop.

    Returns
    -------
    numpy.ndarray
        One row per output instant, fields of ``runtypes.RECORD_DTYPE``: time [s], theta_b_deg,
        theta_p_deg [deg], omega_b, omega_p [rad/s], tau, tau_ref, tau_d [N m], mode, the limit flags,
        i_a [A] and v_a [V].
    """
    if controller is not None:
        return _simulate_with(scenario, controller, fmu_dir, progress, stop, ssp)
    if direct:
        return simulate_direct(scenario.to_setup(), progress, stop)
    return _through_fmus(scenario, fmu_dir, progress, stop, ssp)


def _through_fmus(scenario: Scenario, fmu_dir, progress, stop, ssp, controller=None) -> np.ndarray:
    """The scenario's .ssp run by the master: in this process, or, with a user's controller FMU (its
    ``ControllerFmu``), in a watched child process (``isolated.co_simulate_isolated``); the .ssp kept at ``ssp``
    when the run went to its end."""
    from .engines.isolated import co_simulate_isolated

    run = co_simulate if controller is None else co_simulate_isolated
    with tempfile.TemporaryDirectory(prefix="acrobike-") as tmp:
        system = make_ssp(scenario, fmu_dir, Path(tmp) / f"{scenario.name}.ssp", controller=controller)
        rows = run(system, scenario.stop_time, scenario.rates.output, progress, stop)
        if ssp is not None:   # kept only when the run went to its end
            Path(ssp).parent.mkdir(parents=True, exist_ok=True)
            shutil.move(system, ssp)
        return rows


def controller_scenario(scenario: Scenario, fmu) -> Scenario:
    """The scenario with the controller FMU's own communication step (its DefaultExperiment stepSize), unless
    the scenario's was set (``rates.controller`` in ``with_set``)."""
    if fmu.step is None or "controller" in scenario.rates_set:
        return scenario
    return scenario.with_set([f"rates.controller={fmu.step!r}"])


def _simulate_with(scenario: Scenario, controller, fmu_dir, progress, stop, ssp) -> np.ndarray:
    from .external import PythonControllerBlock, check_controller_fmu, controller_parameters, is_fmu, python_controller

    with_drive = "motor" in scenario.instances
    if is_fmu(controller):
        fmu = check_controller_fmu(controller, with_drive)
        return _through_fmus(controller_scenario(scenario, fmu), fmu_dir, progress, stop, ssp, controller=fmu)
    from .engines.blocks import build
    from .engines.direct import run_blocks

    setup = scenario.to_setup()
    blocks = build(setup)
    block = PythonControllerBlock(python_controller(controller), controller_parameters(setup), with_drive)
    return run_blocks(dataclasses.replace(blocks, controller=block), setup.disturbance, progress, stop)
