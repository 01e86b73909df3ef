"""Helpers for the plain host scripts: fmpy only, nothing of the project."""

import ctypes
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

NAMES = ("BicycleAcrobot", "DCMotorDrive", "Supervisor", "Sensors", "TorqueActuator")


def load(fmu_dir, name, instance, unzipdir=None, callbacks=None, logging_on=False, md=None):
    """(FMU2Slave instantiated, {variable name: valueReference}, unzip directory); ``md``: the model description,
    read here when not given."""
    path = f"{fmu_dir}/{name}.fmu"
    md = md or read_model_description(path)
    unzipdir = unzipdir or extract(path)
    f = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=name, instanceName=instance)
    f.instantiate(callbacks=callbacks, loggingOn=logging_on)
    return f, {v.name: v.valueReference for v in md.modelVariables}, unzipdir


def status(call, *args):
    """The fmi2Status of a raw FMI call (fmpy's _functions, no exception on failure)."""
    return int(call(*args))


def vrs(*refs):
    return (ctypes.c_uint * len(refs))(*refs)


def reals(n):
    return (ctypes.c_double * n)()


def integers(n):
    return (ctypes.c_int * n)()


def check(condition, message):
    if not condition:
        print(f"FAILED: {message}", flush=True)
        sys.exit(3)
