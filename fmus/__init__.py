"""The three FMUs (BicycleAcrobot, DCMotorDrive, Supervisor): build, staleness, host support."""

from .build import DEFAULT_OUT, FMU_NAMES, build_all, is_stale
from .host import Fmu, finalize_pythonfmu_libraries, host_env_lines

__all__ = ["DEFAULT_OUT", "FMU_NAMES", "Fmu", "build_all", "finalize_pythonfmu_libraries", "host_env_lines",
           "is_stale"]
