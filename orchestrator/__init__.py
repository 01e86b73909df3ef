"""Orchestration of the bicycle Acrobot: scenarios, the direct simulation, the FMU master, sweeps, the report.

The Python API is importable from here (each loaded on first use, so importing the package stays light):
``load_scenario``, ``scenario_names`` and ``Scenario.with_set``; ``simulate``; ``evaluate``; ``write_csv``,
``read_result``, ``plot_trace`` and ``animate``; ``roa_map`` and ``sweep``. README "Python API" shows them at work.
"""

_API = {"load_scenario": "scenario", "scenario_names": "scenario", "Scenario": "scenario", "simulate": "run",
        "evaluate": "sweeps", "write_csv": "recording", "read_result": "recording", "plot_trace": "plotting",
        "roa_map": "sweeps", "sweep": "sweeps", "animate": "animation"}
__all__ = ["Scenario", "animate", "evaluate", "load_scenario", "plot_trace", "read_result", "roa_map",
           "scenario_names", "simulate", "sweep", "write_csv"]


def __getattr__(name):
    if name in _API:
        import importlib

        return getattr(importlib.import_module(f".{_API[name]}", __name__), name)
    raise AttributeError(f"module 'orchestrator' has no attribute {name!r}")
