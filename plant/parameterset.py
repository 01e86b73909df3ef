"""What the parameter classes of the blocks share: fields with unit, description, source and
bounds, and building, changing and listing them.

``PlantParams``, ``MotorParams``, ``ControllerParams`` and ``SensorParams`` are frozen dataclasses that inherit from
``ParameterSet`` and declare their fields with ``parameter``. The field metadata is the one
declaration of each parameter: the FMUs' variables, docs/fmus.md and the command line's checks are
generated from it.
"""

from __future__ import annotations

from dataclasses import field, fields, replace
from typing import Any, ClassVar, Mapping


def parameter(default: Any, unit: str, description: str, source: str = "",
              bounds: tuple[float, float] | None = None) -> Any:
    """A dataclass field with its unit, description, source and, for numbers, bounds [min, max].

    Parameters
    ----------
    default : Any
        The value when none is given.
    unit : str
        The SI unit ("" or "-" for none).
    description : str
        What it is, for docstrings, the FMU's description and docs/fmus.md.
    source : str
        Where it comes from: a table or equation of the thesis, or the reason for our choice.
    bounds : tuple of float, optional
        [min, max] of a number, also the FMU variable's min and max; None for options and Booleans.

    Returns
    -------
    dataclasses.Field
    """
    meta = {"unit": unit, "description": description, "source": source}
    if bounds is not None:
        meta.update(min=bounds[0], max=bounds[1])
    return field(default=default, metadata=meta)


def option_name(codes: Mapping[str, int], code: Any, what: str) -> str:
    """The name of option ``code`` in ``codes`` (name → Integer code, as the FMUs declare them).

    Parameters
    ----------
    codes : Mapping[str, int]
        An option table: ``plant.LIMIT_MODELS``, ``motor.CONTROL_MODES``, ``controller.STRATEGIES`` …
    code : int
        The Integer value.
    what : str
        The parameter's name for the message.

    Returns
    -------
    str
        The option's name; ValueError listing the choices if ``code`` is none of them.
    """
    for name, value in codes.items():
        if value == code and not isinstance(code, bool):
            return name
    choices = ", ".join(f"{value} {name}" for name, value in sorted(codes.items(), key=lambda item: item[1]))
    raise ValueError(f"parameter {what} must be one of {choices}; got {code!r}")


class ParameterSet:
    """from_dict, with_ and field_info for a frozen dataclass of ``parameter`` fields.

    ``KIND`` names the block in messages ("plant", "motor", "controller").
    """

    KIND: ClassVar[str] = "block"

    @classmethod
    def check_names(cls, names) -> None:
        """ValueError naming the first of ``names`` that is not a field."""
        known = {f.name for f in fields(cls)}
        for name in names:
            if name not in known:
                raise ValueError(f"unknown {cls.KIND} parameter {name!r}; known: {', '.join(sorted(known))}")

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]):
        """Build from a mapping of field names (the others at their defaults); ValueError for an unknown
        name or a value the class refuses."""
        cls.check_names(values)
        return cls(**values)

    def with_(self, **changes: Any):
        """A copy with ``changes`` applied, checked as the constructor checks; ValueError for an unknown name."""
        self.check_names(changes)
        return replace(self, **changes)

    @classmethod
    def field_info(cls) -> list[tuple[str, Any, str, str, str, float | None, float | None]]:
        """(name, default, unit, description, source, min, max) for every field, in declaration order;
        min and max None for options and Booleans."""
        return [(f.name, f.default, f.metadata["unit"], f.metadata["description"], f.metadata["source"],
                 f.metadata.get("min"), f.metadata.get("max")) for f in fields(cls)]
