"""The drive FMU's parameter values as the Python model takes them.

DCMotorDrive.fmu (``fmus.variables.motor_spec``) has the MotorParams fields except ``NOT_EXPOSED``,
``control_mode`` as its Integer code (``CONTROL_MODES``) and ``feed_forward`` as a Boolean.
``from_fmu_values`` is the one mapping, used by the FMU and by the orchestrator alike.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any, Mapping

from plant.parameterset import option_name

from .params import CONTROL_MODES, MotorParams

#: MotorParams fields the FMU does not have: a flag for the caller that puts the rotor in the plant.
NOT_EXPOSED = ("reflect_rotor_inertia",)


def from_fmu_values(values: Mapping[str, Any]) -> MotorParams:
    """The MotorParams of the drive FMU's parameter values.

    Parameters
    ----------
    values : Mapping[str, Any]
        Every parameter of DCMotorDrive.fmu by name (other names are ignored).

    Returns
    -------
    MotorParams
        ValueError for an unknown control-mode code or a value MotorParams refuses.
    """
    args = {f.name: values[f.name] for f in fields(MotorParams) if f.name not in NOT_EXPOSED}
    args["control_mode"] = option_name(CONTROL_MODES, values["control_mode"], "control_mode")
    args["feed_forward"] = bool(values["feed_forward"])
    return MotorParams.from_dict(args)
