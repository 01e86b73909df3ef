"""Stand-in for controller/lqr.py inside Supervisor.fmu, which has no python-control.

The FMU receives its gains as parameters (K_1..K_4, K_pfl_1..K_pfl_4, designed at build
time), so the supervisor never designs one at run time.
"""


def _not_here(*args, **kwargs):
    raise RuntimeError("Supervisor.fmu takes its LQR gains as parameters K_1..K_4 and K_pfl_1..K_pfl_4")


design_lqr = upright_lqr = pfl_lqr = _not_here
