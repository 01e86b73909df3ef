"""The README's Python examples run as written, from an empty folder."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.DOTALL)


def test_the_readme_has_its_examples():
    assert len(BLOCKS) >= 3
    assert any("simulate(" in b and "plot_trace(" in b for b in BLOCKS)


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_example_runs(index, tmp_path):
    script = tmp_path / "example.py"
    script.write_text(BLOCKS[index], encoding="utf-8")
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip(), "the example prints its result"
    if "plot_trace(" in BLOCKS[index]:
        assert (tmp_path / "lqr.png").stat().st_size > 10_000 and (tmp_path / "lqr.csv").is_file()
        assert (tmp_path / "lqr.gif").stat().st_size > 10_000
