"""The five FMUs (BicycleAcrobot, DCMotorDrive, Supervisor, Sensors, TorqueActuator): build, staleness, host support.

``build_all(out_dir)``, ``is_stale(out_dir)``, ``host_env_lines()``, ``Fmu`` (the fmpy wrapper of the
master, the tests and the tools) and its ``FmuError``, ``FMU_NAMES`` and ``DEFAULT_OUT``;
``python -m fmus.build [--out DIR]``.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "DEFAULT_OUT": "build", "FMU_NAMES": "build", "build_all": "build", "is_stale": "build",
    "Fmu": "host", "FmuError": "host", "host_env_lines": "host",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    # lazy, so that ``python -m fmus.build`` does not import fmus.build twice
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
