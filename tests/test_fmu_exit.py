"""A process that used the FMUs exits cleanly, every time (pythonfmu issue #229)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import fmus

RUNS = 20


def test_twenty_processes_exit_cleanly(fmu_paths, tmp_path):
    script = tmp_path / "child.py"
    script.write_text(textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(Path(fmus.__file__).parent.parent)!r})
        from fmus.host import Fmu, finalize_pythonfmu_libraries
        p = Fmu({str(fmu_paths["BicycleAcrobot"])!r}, "p").init({{"theta_b0": 0.005, "theta_p0": 0.01}})
        s = Fmu({str(fmu_paths["Supervisor"])!r}, "s").init()
        t = 0.0
        for k in range(100):
            s.set(theta_b=p.get("theta_b"), theta_p=p.get("theta_p"), omega_b=p.get("omega_b"), omega_p=p.get("omega_p"))
            assert s.step(t, 1e-3) == 0
            p.set(tau=s.get("tau_ref"))
            assert p.step(t, 1e-3) == 0
            t += 1e-3
        p.close()
        s.close()
        assert len(finalize_pythonfmu_libraries()) == 2
        print("done", flush=True)
    """))
    codes = []
    for _ in range(RUNS):
        r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=60)
        codes.append((r.returncode, r.stdout.strip(), r.stderr[-500:]))
    bad = [c for c in codes if c[0] != 0 or c[1] != "done"]
    assert not bad, f"{len(bad)}/{RUNS} runs failed: {bad[:3]}"
