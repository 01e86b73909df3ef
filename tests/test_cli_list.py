"""`acrobike list`: the scenarios grouped by family, in aligned columns, read from their TOML headers only."""

import re

from orchestrator.cli import FAMILIES, list_lines, scenario_family, scenario_header
from orchestrator.config.scenario import load_scenario, scenario_names

from conftest import cli as acrobike

HEADINGS = [heading for heading, _ in FAMILIES]


def _groups(lines):
    """{heading: [scenario line, ...]} of `acrobike list`'s lines."""
    groups, heading = {}, None
    for line in lines:
        if line.startswith("  "):
            groups[heading].append(line)
        elif line:
            heading = line
            groups[heading] = []
    return groups


def test_list_groups_the_scenarios_by_family_in_order():
    result = acrobike("list")
    assert result.returncode == 0, result.stderr
    groups = _groups(result.stdout.splitlines())
    assert list(groups) == HEADINGS, "every family present, in FAMILIES' order, no `other`"
    names = {heading: [line.split()[0] for line in lines] for heading, lines in groups.items()}
    assert sorted(n for group in names.values() for n in group) == scenario_names()
    assert names[HEADINGS[0]][:2] == ["fig4_04", "fig4_07"] and all(
        not n.endswith(("_1khz", "_1ms", "_tuned")) for n in names[HEADINGS[0]])
    assert all(n.endswith("_1khz") for n in names[HEADINGS[1]]) and len(names[HEADINGS[1]]) == len(names[HEADINGS[0]])
    assert names[HEADINGS[2]] == ["fig4_29_1ms", "fig4_30_1ms", "fig4_31_1ms", "fig4_37_1ms"]
    assert names[HEADINGS[3]] == ["fig4_36_tuned", "fig4_37_tuned"]
    assert names[HEADINGS[4]] == ["swingup", "swingup_motor", "swingup_optimal"]
    assert names[HEADINGS[5]] == ["default", "default_sensors"]


def test_list_aligns_its_columns():
    rows = [line for line in list_lines() if line.startswith("  ")]
    system_at = {re.match(r"  \S+ +", line).end() for line in rows}
    title_at = {re.match(r"  \S+ +\S+ +", line).end() for line in rows}
    assert len(system_at) == 1 and len(title_at) == 1, (system_at, title_at)
    longest = max(map(len, scenario_names()))
    assert system_at == {2 + longest + 2}
    line = next(r for r in rows if r.split()[0] == "default_sensors")
    assert line[system_at.pop():].startswith("motor_sensors  default with measured states")


def test_list_shows_each_scenarios_title_system_and_source():
    rows = {line.split()[0]: line for line in list_lines() if line.startswith("  ")}
    for name in ("fig4_24", "swingup_motor", "default"):
        s = load_scenario(name)
        assert rows[name].split()[1] == s.system
        assert rows[name].endswith(f"{s.title} ({s.source})"), rows[name]


def test_a_missing_header_comes_from_the_base(tmp_path):
    (tmp_path / "a.toml").write_text('title = "the base"\nsource = "Fig. 1"\nsystem = "motor"\n', encoding="utf-8")
    (tmp_path / "b.toml").write_text('base = "a"\ntitle = "its variant"\n', encoding="utf-8")
    (tmp_path / "c.toml").write_text('base = "c.toml"\n', encoding="utf-8")  # a cycle ends
    assert scenario_header(tmp_path / "b.toml") == {"title": "its variant", "source": "Fig. 1", "system": "motor"}
    assert scenario_header(tmp_path / "c.toml") == {}
    assert list_lines(tmp_path) == ["other", "  a  motor  the base (Fig. 1)", "  b  motor  its variant (Fig. 1)",
                                    "  c  ideal  c"]


def test_the_families():
    assert scenario_family("fig4_18a") == HEADINGS[0] and scenario_family("fig4_18a_1khz") == HEADINGS[1]
    assert scenario_family("default_sensors") == HEADINGS[5] and scenario_family("mine") == "other"


def test_list_imports_nothing_heavy():
    """`list` reads the TOML files only: no scenario loader (it designs gains), no numpy, no fmpy, no master."""
    import subprocess
    import sys

    code = ("import io, sys, contextlib\nfrom orchestrator.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n    assert main(['list']) == 0\n"
            "print(sorted(m for m in ('numpy', 'fmpy', 'orchestrator.config.scenario', 'orchestrator.engines.master') "
            "if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_the_parsers_balance_text_states_the_criterion_s_numbers():
    """The CLI's help says the balance criterion in words of its own (the parser imports no numpy): the same
    numbers as orchestrator.evaluation.criterion's."""
    from orchestrator.cli import BALANCE_HELP
    from orchestrator.evaluation.criterion import BALANCE_ANGLE_DEG, BALANCE_RATE, BALANCE_WINDOW

    assert (f"within {BALANCE_ANGLE_DEG:g} deg of upright" in BALANCE_HELP and f"within {BALANCE_RATE:g} rad/s"
            in BALANCE_HELP and f"last {BALANCE_WINDOW:g} s" in BALANCE_HELP)
