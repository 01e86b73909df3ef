"""The README's Python examples run as written, from an empty folder, and print what the README says they print."""

from __future__ import annotations

import contextlib
import io
import math
import re
import runpy
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
TEXT = README.read_text(encoding="utf-8")
BLOCKS = re.findall(r"```python\n(.*?)```", TEXT, flags=re.DOTALL)
#: (example, what it prints): each Python block, then a line starting "prints" and a plain fenced block
EXAMPLES = re.findall(r"```python\n(.*?)```\nprints[^\n]*:\n```\n(.*?)```", TEXT, flags=re.DOTALL)
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?|nan")


def _numbers_and_text(printed: str) -> tuple[list[str], str]:
    """The numbers of a printout, and its text with each number replaced by # and blanks collapsed."""
    return NUMBER.findall(printed), " ".join(NUMBER.sub("#", printed).split())


def _tolerance(expected: str) -> float:
    """One unit in the last digit the README prints (1.943: 0.001); an integer is exact."""
    mantissa, _, exponent = expected.lower().partition("e")
    if "." not in mantissa:
        return 0.0 if not exponent else 10.0 ** int(exponent)
    return 10.0 ** (-len(mantissa.split(".")[1]) + int(exponent or 0))


def differences(printed: str, expected: str) -> list[str]:
    """What a printout has that the README's does not: other text, another count of numbers, or a number
    beyond one unit in the README's last digit (NaN only for NaN).

    Parameters
    ----------
    printed, expected : str
        The example's stdout and the README's ``prints`` block.

    Returns
    -------
    list of str
        One message per difference; [] if the printout is the README's.
    """
    got, got_text = _numbers_and_text(printed)
    want, want_text = _numbers_and_text(expected)
    if got_text != want_text or len(got) != len(want):
        return [f"printed {printed.strip()!r}, the README says {expected.strip()!r}"]
    problems = []
    for g, w in zip(got, want, strict=True):
        if w == "nan" or g == "nan":
            ok = g == w
        else:
            ok = math.isclose(float(g), float(w), rel_tol=0.0, abs_tol=_tolerance(w) * (1 + 1e-9))
        if not ok:
            problems.append(f"{g} where the README prints {w}")
    return problems


def test_every_example_shows_what_it_prints():
    assert len(BLOCKS) >= 3
    assert len(EXAMPLES) == len(BLOCKS), "each ```python block is followed by its `prints:` block"
    assert any("simulate(" in b and "plot_trace(" in b for b in BLOCKS)
    assert any("sweep(" in b for b in BLOCKS) and any("roa_map(" in b for b in BLOCKS)


def test_a_printout_is_compared_number_by_number():
    """Anti-test of the comparison: each way a printout can differ is found."""
    assert differences("[1 0] [1.943   nan]\n", "[1 0] [1.943   nan]") == []
    assert differences("1 2.0514 0.00008", "1 2.051 0.00008") == []
    assert differences("1 2.053 0.00008", "1 2.051 0.00008") == ["2.053 where the README prints 2.051"]
    assert differences("0 2.051 0.00008", "1 2.051 0.00008") == ["0 where the README prints 1"]
    assert differences("[1 1.943]", "[1 nan]") == ["1.943 where the README prints nan"]
    assert differences("5.0 kg: [1 1]", "5.0 N m: [1 1]") and differences("[1 1 1]", "[1 1]")


@pytest.mark.parametrize("index", range(len(EXAMPLES)))
def test_readme_example_prints_what_the_readme_says(index, tmp_path, monkeypatch):
    """Each example as a script run as ``__main__`` from an empty folder, in this process (its imports warm);
    its local Dask cluster in-process (ACROBIKE_DASK_PROCESSES=0: the same runs, without starting a worker
    process per core, which tests/test_throw.py and tests/test_sweep_commands.py do)."""
    code, expected = EXAMPLES[index]
    script = tmp_path / "example.py"
    script.write_text(code, encoding="utf-8")
    monkeypatch.setenv("ACROBIKE_DASK_PROCESSES", "0")
    monkeypatch.chdir(tmp_path)
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        runpy.run_path(str(script), run_name="__main__")
    problems = differences(printed.getvalue(), expected)
    assert not problems, "; ".join(problems)
    if "plot_trace(" in code:
        assert (tmp_path / "lqr.png").stat().st_size > 10_000 and (tmp_path / "lqr.csv").is_file()
        assert (tmp_path / "lqr.gif").stat().st_size > 10_000
