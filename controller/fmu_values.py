"""The Supervisor's and the Sensors FMU's parameter values as the Python models take them.

Supervisor.fmu (``fmus.variables.supervisor_spec``) has the ControllerParams fields, with the
``OPTIONS`` as their Integer codes and each gain of ``GAINS`` as ``design_<gain>`` and
``<gain>_1`` … ``<gain>_4``, and the plant-model fields of PlantParams (``PLANT_MODEL_FIELDS``).
``from_fmu_values`` is the one mapping, used by the FMU and by the orchestrator alike.
"""

from __future__ import annotations

from typing import Any, Mapping

from plant import PlantParams
from plant.parameterset import option_name

from .params import PFL_INERTIAS, PLANT_MODEL_FIELDS, STRATEGIES, U0_MODES, ControllerParams
from .sensors import RATE_ESTIMATORS, SensorParams

#: ControllerParams fields that are Integer codes in the FMU: field -> option table.
OPTIONS = {"strategy": STRATEGIES, "u0_mode": U0_MODES, "pfl_inertia": PFL_INERTIAS}
#: ControllerParams gain fields, each design_<gain> and <gain>_1..<gain>_4 in the FMU.
GAINS = ("K", "K_pfl")
#: The start values of <gain>_1..<gain>_4: the continuous designs for the default plant with the default
#: weights (Eq. 4.14-4.16, Eq. 4.39-4.40) [N m/rad, N m/rad, N m s/rad, N m s/rad; 1/s², 1/s², 1/s, 1/s].
#: Written as numbers because the Riccati solution's last digits (1e-13 relative) depend on the machine's
#: LAPACK kernels: an FMU's declared start values must not; tests/test_master.py checks them against
#: the design to 1e-9.
START_GAINS = {"K": (-975.6281046019716, -57.236419839820634, -227.34411813139135, -19.74186292024012),
               "K_pfl": (-9180.468511861516, -570.2094783355988, -2154.7583537137616, -173.94804879131516)}


def gain_names(gain: str) -> list[str]:
    """The FMU parameters of the four gains of ``gain`` ("K" or "K_pfl")."""
    return [f"{gain}_{i}" for i in range(1, 5)]


def _gains(values: Mapping[str, Any], gain: str) -> tuple[float, ...] | None:
    """None (designed from the model) or the four given gains; ValueError for a given gain that
    would be ignored (one that is not its start value, ``START_GAINS``)."""
    given = tuple(float(values[name]) for name in gain_names(gain))
    if not values[f"design_{gain}"]:
        return given
    for name, k, start in zip(gain_names(gain), given, START_GAINS[gain], strict=True):
        if k != start:
            raise ValueError(f"{name} = {k!r} is set but design_{gain} is true, so it would be ignored; "
                             f"set design_{gain} false to use {gain}_1..{gain}_4")
    return None


def from_fmu_values(values: Mapping[str, Any]) -> tuple[ControllerParams, PlantParams]:
    """The ControllerParams and the controller's plant model of the Supervisor FMU's parameter values.

    Parameters
    ----------
    values : Mapping[str, Any]
        Every parameter of Supervisor.fmu by name (other names are ignored).

    Returns
    -------
    params : ControllerParams
    model : PlantParams
        ValueError for an unknown option code, a gain given while it is designed, or a value the
        classes refuse.
    """
    args = {f[0]: values[f[0]] for f in ControllerParams.field_info() if f[0] not in (*OPTIONS, *GAINS)}
    args.update({name: option_name(table, values[name], name) for name, table in OPTIONS.items()})
    args.update({gain: _gains(values, gain) for gain in GAINS})
    model = PlantParams.from_dict({name: values[name] for name in PLANT_MODEL_FIELDS})
    return ControllerParams.from_dict(args), model


def sensor_params_from_fmu_values(values: Mapping[str, Any]) -> SensorParams:
    """The SensorParams of the Sensors FMU's parameter values (``rate_estimator`` as its Integer code).

    Parameters
    ----------
    values : Mapping[str, Any]
        Every parameter of Sensors.fmu by name (other names are ignored).

    Returns
    -------
    SensorParams
        ValueError for an unknown estimator code or a value SensorParams refuses.
    """
    args = {f[0]: values[f[0]] for f in SensorParams.field_info()}
    args["rate_estimator"] = option_name(RATE_ESTIMATORS, values["rate_estimator"], "rate_estimator")
    return SensorParams.from_dict(args)

