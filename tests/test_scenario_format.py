"""The scenario format: a file lists what differs from its base; unknown keys, blocks its system lacks,
base cycles and unset parameters are errors of one line; options by name; "did you mean" for names."""

import math
import tomllib

import pytest

from orchestrator.config.scenario import (
    BLOCKS,
    ROOT,
    SCENARIO_DIR,
    load_scenario,
    required,
    scenario_data,
    scenario_names,
    si_block,
)

from conftest import cli as acrobike


def _write(folder, name, text):
    path = folder / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_default_lists_every_declared_parameter_rate_and_push_field():
    """`default` is the root: every parameter a run reads is in its file, none from an FMU start value."""
    data = tomllib.loads((SCENARIO_DIR / f"{ROOT}.toml").read_text(encoding="utf-8"))
    assert "base" not in data
    for block in ("plant", "motor", "controller"):
        written = si_block(ROOT, data["system"], block, data[block])
        missing = [n for n in required(block) if n not in written]
        assert not missing, f"default.toml lacks {block}: {missing}"
    assert set(data["rates"]) == {"plant", "motor", "controller", "output", "sensors"}
    assert set(data["disturbance"]) == {"magnitude", "start", "duration"}
    assert {"title", "source", "system", "stop_time"} <= set(data)


def test_every_shipped_file_names_its_base_has_a_title_and_lists_only_differences():
    """Each file (but `default`) names its base, a `_1khz` file its thesis-timing twin; no value it lists
    equals its base's; at most 14 parameters differ (`swingup_optimal`: its drive, its strategy's
    weights and the controller's model of the drive)."""
    for name in scenario_names():
        data = tomllib.loads((SCENARIO_DIR / f"{name}.toml").read_text(encoding="utf-8"))
        assert isinstance(data.get("title"), str) and data["title"], name
        if name == ROOT:
            continue
        twin = name.removesuffix("_1khz")
        assert data["base"] == (twin if twin != name else data["base"]), name
        base = scenario_data(data["base"])
        listed = 0
        for block in (b for b in BLOCKS if b in data):
            for key, value in si_block(name, scenario_data(name)["system"], block, data.get(block, {})).items():
                listed += 1
                assert block not in base or base[block].get(key) != value or type(base[block][key]) is not type(
                    value), f"{name}: {block}.{key} repeats its base's value"
        assert listed <= 14, f"{name}: {listed} parameters"


def test_a_file_without_base_is_based_on_default(tmp_path):
    path = _write(tmp_path, "mine", 'title = "mine"\n[plant]\ntheta_b0_deg = 0.25\n')
    mine, default = load_scenario(str(path)), load_scenario(ROOT)
    assert mine.system == "motor" and mine.stop_time == default.stop_time
    assert mine.params["plant"]["theta_b0"] == math.radians(0.25)
    assert mine.params["controller"] == default.params["controller"]
    assert mine.regression == {} and mine.title == "mine"


def test_a_base_is_a_name_or_a_path_beside_the_file(tmp_path):
    _write(tmp_path, "parent", 'title = "p"\nbase = "fig4_24_1khz"\n[controller]\nkp = 650.0\n')
    child = _write(tmp_path, "child", 'title = "c"\nbase = "parent.toml"\n[controller]\nkd = 10.0\n')
    scenario = load_scenario(str(child))
    assert scenario.system == "ideal" and "motor" not in scenario.params
    assert (scenario.params["controller"]["kp"], scenario.params["controller"]["kd"]) == (650.0, 10.0)
    assert scenario.rates.controller == 1e-3


def test_options_by_name_or_code():
    by_name = load_scenario("fig4_04").with_set(["controller.strategy=lai", "controller.u0_mode='atan'"])
    assert by_name.params["controller"]["strategy"] == 2 and by_name.params["controller"]["u0_mode"] == 2
    assert load_scenario("default_sensors").params["sensors"]["rate_estimator"] == 1


BAD_FILES = [
    ('title = "x"\nbase = "fig4_24"\n[motor]\nV_batt = 12.0\n', "a [motor] section, but system 'ideal' has no motor"),
    ('title = "x"\n[controller]\nkpp = 3.0\n', "unknown parameter controller.kpp; did you mean `controller.kp`?"),
    ('title = "x"\nstop_tme = 3.0\n', "unknown key 'stop_tme'; did you mean `stop_time`?"),
    ('title = "x"\nbase = "fig4_24_1kh"\n', "unknown scenario 'fig4_24_1kh'; did you mean `fig4_24_1khz`?"),
    ('title = "x"\n[controller]\nstrategy = "lqrr"\n', "'lqrr' is not an option; did you mean `lqr`?"),
    ('title = "x"\n[plant]\ntheta_b0 = 0.01\ntheta_b0_deg = 0.5\n', "plant.theta_b0 is given twice"),
    ('title = "x"\nbase = "default_sensors"\nsystem = "ideal_sensors"\n[motor]\nR = 3.0\n', "has no motor"),
    ('title = "x"\nbase = "fig4_24"\nsystem = "ideal_sensors"\n', "sensors.sample_period is not set"),
]


@pytest.mark.parametrize("text, message", BAD_FILES)
def test_a_bad_file_is_one_value_error(tmp_path, text, message):
    path = _write(tmp_path, "bad", text)
    with pytest.raises(ValueError) as info:
        load_scenario(str(path))
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_base_cycle_is_an_error(tmp_path):
    _write(tmp_path, "a", 'title = "a"\nbase = "b.toml"\n')
    _write(tmp_path, "b", 'title = "b"\nbase = "a.toml"\n')
    with pytest.raises(ValueError, match=r"^scenario a: its bases form a cycle: a -> b -> a$"):
        load_scenario(str(tmp_path / "a.toml"))


@pytest.mark.parametrize("args, message", [
    (("run", "defualt", "--direct"), "unknown scenario 'defualt'; did you mean `default`?"),
    (("run", "default", "--direct", "--set", "plant.mp=5"), "unknown parameter plant.mp; did you mean `plant.m_p`?"),
    (("run", "default", "--direct", "--set", "controller.strategy=lqrr"), "did you mean `lqr`?"),
])
def test_the_cli_says_what_was_meant_in_one_line_with_exit_code_2(args, message, tmp_path):
    result = acrobike(*args, "--out", str(tmp_path))
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1 and message in lines[0], result.stderr


def test_the_cli_refuses_a_motor_section_in_an_ideal_file(tmp_path):
    path = _write(tmp_path, "bad", 'title = "x"\nbase = "fig4_24"\n[motor]\nV_batt = 12.0\n')
    result = acrobike("run", str(path), "--direct", "--out", str(tmp_path))
    assert result.returncode == 2 and "has no motor" in result.stderr and "Traceback" not in result.stderr


def test_the_reference_in_docs_scenarios_md_is_current():
    """`make references` (orchestrator.config.scenario_reference) rewrites it from the declarations."""
    from orchestrator.config.scenario_reference import BEGIN, DOC_PATH, updated

    text = DOC_PATH.read_text(encoding="utf-8")
    assert updated(text) == text, "docs/scenarios.md's reference is stale: `make references` rewrites it"
    reference = text.split(BEGIN, 1)[1]
    assert "| `theta_b0`, `theta_b0_deg` | rad |" in reference and reference.count("\n| `") >= 100
    assert '`"learned_throw"` 6' in reference
