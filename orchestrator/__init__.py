"""Orchestration of the bicycle Acrobot: scenarios, the direct simulation, the FMU master, sweeps, the report.

The sweep API is importable from here: ``from orchestrator import load_scenario, roa_map, sweep``
(loaded on first use, so importing the package stays light).
"""

_API = {"load_scenario": "scenario", "roa_map": "sweeps", "sweep": "sweeps"}


def __getattr__(name):
    if name in _API:
        import importlib

        return getattr(importlib.import_module(f".{_API[name]}", __name__), name)
    raise AttributeError(f"module 'orchestrator' has no attribute {name!r}")
