"""Orchestration of the bicycle Acrobot: scenarios, the direct simulation, the FMU master, sweeps, the report.

The Python API is importable from here (each loaded on first use, so importing the package stays light):
``load_scenario``, ``scenario_names`` and ``Scenario.with_set``; ``simulate``; ``evaluate``; ``write_csv``,
``read_result``, ``plot_trace`` and ``animate``; ``roa_map`` and ``sweep``. README "Python API" shows them at work.

The parts, from the ground up (each imports only those before it):
``runtypes``, ``paths``, ``interrupt``, ``external``: what every part shares (a run's Setup and its record, where
the files are, Ctrl-C, a user's controller); ``evaluation``: the numbers of a run; ``config``: scenarios,
parameters, system files; ``engines``: direct, batch and the FMU master; ``run``: ``simulate``, which picks an
engine; ``output``: traces, plots, animations; ``studies``: sweeps, the report, the benchmarks; ``cli``: acrobike.
"""

_API = {"load_scenario": "config.scenario", "scenario_names": "config.scenario", "Scenario": "config.scenario",
        "simulate": "run", "evaluate": "studies.sweeps", "write_csv": "output.recording",
        "read_result": "output.recording", "plot_trace": "output.plotting", "roa_map": "studies.sweeps",
        "sweep": "studies.sweeps", "animate": "output.animation"}
__all__ = ["Scenario", "animate", "evaluate", "load_scenario", "plot_trace", "read_result", "roa_map",
           "scenario_names", "simulate", "sweep", "write_csv"]


def __getattr__(name):
    if name in _API:
        import importlib

        return getattr(importlib.import_module(f".{_API[name]}", __name__), name)
    raise AttributeError(f"module 'orchestrator' has no attribute {name!r}")
