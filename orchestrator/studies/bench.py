"""Benchmark: the default scenario for 10 s of simulated time, four ways in one process.

direct (the batch engine's loop over the models' kernels, numba's build), direct uncompiled (the same
kernels as Python, the arithmetic the FMUs run), the fmpy master (this package) and libcosim (libcosimpy,
from the same .ssp: same FMUs, parameters and step sizes). The push is left out so that
all three do the same work (libcosim has no input for it). Prints wall times, real-time
factors and ratios measured in this run.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from plant import Pulse

from ..config.scenario import load_scenario
from ..config.ssp import make_ssp
from ..engines.direct import simulate_direct
from ..engines.master import co_simulate
from ..run import DEFAULT_FMU_DIR

SIM_TIME = 10.0


def _libcosim(ssp: Path, stop_time: float) -> float:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(str(ssp))
    start = time.perf_counter()
    execution.simulate_until(target_time=int(round(stop_time * 1e9)))
    return time.perf_counter() - start


def main() -> int:
    """Print the master's time over the direct path's (and over libcosim's) on `default`; exit code 0."""
    import fmus

    if fmus.is_stale(DEFAULT_FMU_DIR):
        fmus.build_all(DEFAULT_FMU_DIR)
    scenario = load_scenario("default")
    scenario.stop_time = SIM_TIME
    scenario.disturbance = Pulse()
    timings = {}
    import scipy.linalg  # noqa: F401 - imported before timing: the direct run designs its LQR gains with it

    from ..engines.batch import prepare, simulate_batch

    prepare()
    start = time.perf_counter()
    simulate_direct(scenario.to_setup())
    timings["direct"] = time.perf_counter() - start
    start = time.perf_counter()
    simulate_batch([scenario.to_setup()], traces=True, compiled=False)
    timings["direct, Python"] = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as tmp:
        ssp = make_ssp(scenario, DEFAULT_FMU_DIR, Path(tmp) / "default.ssp")
        start = time.perf_counter()
        co_simulate(ssp, SIM_TIME, scenario.rates.output)
        timings["fmpy master"] = time.perf_counter() - start
        try:
            timings["libcosim"] = _libcosim(ssp, SIM_TIME)
        except ImportError:
            print("libcosimpy is not installed: `pip install libcosimpy`")
    print(f"default scenario, {SIM_TIME:g} s simulated, three FMUs (plant and drive 0.1 ms, controller 1 ms)")
    print(f"{'run':16s} {'wall [s]':>9s} {'real-time factor':>17s}")
    for name, wall in timings.items():
        print(f"{name:16s} {wall:9.2f} {SIM_TIME / wall:17.2f}")
    print(f"master / direct, Python = {timings['fmpy master'] / timings['direct, Python']:.2f}  (target <= 2: "
          "the master's cost over the FMUs' own arithmetic)")
    print(f"master / direct   = {timings['fmpy master'] / timings['direct']:.2f}  (the compiled single run)")
    if "libcosim" in timings:
        print(f"master / libcosim = {timings['fmpy master'] / timings['libcosim']:.2f}  (target < 1)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
