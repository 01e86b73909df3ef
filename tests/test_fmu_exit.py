"""A process that used the FMUs exits cleanly, every time (pythonfmu issue #229)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import fmus

RUNS = 20


def test_twenty_processes_exit_cleanly(fmu_paths, tmp_path):
    """Each child runs plant + supervisor through fmpy and, if installed, through libcosim, then
    calls fmus.finalize_pythonfmu_libraries() and exits normally."""
    script = tmp_path / "child.py"
    script.write_text(textwrap.dedent(f"""
        import gc, sys
        sys.path.insert(0, {str(Path(fmus.__file__).parent.parent)!r})
        from fmus.host import Fmu, finalize_pythonfmu_libraries
        PLANT, SUP = {str(fmu_paths["BicycleAcrobot"])!r}, {str(fmu_paths["Supervisor"])!r}
        STATES = ("theta_b", "theta_p", "omega_b", "omega_p")
        p = Fmu(PLANT, "p").init({{"theta_b0": 0.005, "theta_p0": 0.01}})
        s = Fmu(SUP, "s").init()
        t = 0.0
        for k in range(100):
            s.set(**dict(zip(STATES, p.get(*STATES))))
            assert s.step(t, 1e-3) == 0
            p.set(tau=s.get("tau_ref"))
            assert p.step(t, 1e-3) == 0
            t += 1e-3
        vp = {{k: v.valueReference for k, v in p.vars.items()}}
        vs = {{k: v.valueReference for k, v in s.vars.items()}}
        p.close()
        s.close()
        try:
            from libcosimpy.CosimExecution import CosimExecution
            from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
            from libcosimpy.CosimSlave import CosimLocalSlave
        except ImportError:
            pass
        else:
            log_output_level(CosimLogLevel.ERROR)
            ex = CosimExecution.from_step_size(step_size=1000000)
            ip = ex.add_local_slave(CosimLocalSlave(fmu_path=PLANT, instance_name="plant"))
            ic = ex.add_local_slave(CosimLocalSlave(fmu_path=SUP, instance_name="ctrl"))
            for name in STATES:
                ex.connect_real_variables(ip, vp[name], ic, vs[name])
            ex.connect_real_variables(ic, vs["tau_ref"], ip, vp["tau"])
            assert ex.simulate_until(target_time=100000000)
            del ex
            gc.collect()
        assert len(finalize_pythonfmu_libraries()) >= 2
        print("done", flush=True)
    """))
    codes = []
    for _ in range(RUNS):
        r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=60)
        codes.append((r.returncode, r.stdout.strip(), r.stderr[-500:]))
    bad = [c for c in codes if c[0] != 0 or c[1] != "done"]
    assert not bad, f"{len(bad)}/{RUNS} runs failed: {bad[:3]}"
