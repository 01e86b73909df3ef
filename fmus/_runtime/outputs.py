"""How an FMU reads an output from the model object it wraps.

Each output is declared once, in fmus/variables.py: its name, type, unit, description, its place
in valueReference order and ``read``, where its value is found on the wrapped object (a
``plant.BicyclePlant``, ``motor.DCMotorDrive``, ``controller.Supervisor`` or ``controller.Sensors``):
``(attribute,)`` or ``(attribute, index)``. The slave turns these into readers with ``reader``; the
documentation's standalone runs (fmus/docs.py) use the same function on the same objects. This module
needs nothing of the project, so the project imports it as ``fmus._runtime.outputs`` and each FMU as
its own copy.
"""

from __future__ import annotations

import operator


def reader(read: tuple):
    """The function that reads one output from the wrapped object.

    Parameters
    ----------
    read : tuple
        ``(attribute,)``: the object's attribute; ``(attribute, index)``: that element of it.

    Returns
    -------
    callable
        ``obj -> value``.
    """
    if len(read) == 1:
        return operator.attrgetter(read[0])
    if len(read) == 2:
        get, index = operator.attrgetter(read[0]), read[1]
        return lambda obj: get(obj)[index]
    raise ValueError(f"read {read!r}: expected (attribute,) or (attribute, index)")
