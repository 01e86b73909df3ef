"""The resolved parameters of every shipped scenario against orchestrator/scenarios/resolved.json.

A scenario file lists what differs from its base; the lock holds every value a run reads, so that a
change to a base, a declaration's start value or the loader that changes a scenario shows here.
`make references` (``python -m orchestrator.studies.references --no-traces``) rewrites the lock.
"""

import json

import pytest

from orchestrator.config.scenario import LOCK_PATH, load_scenario, resolved, scenario_names

LOCK = json.loads(LOCK_PATH.read_text(encoding="utf-8"))


def test_the_lock_lists_every_shipped_scenario():
    assert sorted(LOCK) == scenario_names()
    assert len(LOCK) >= 59


@pytest.mark.parametrize("name", scenario_names())
def test_a_scenario_resolves_to_its_locked_values_bit_for_bit(name):
    now = json.loads(json.dumps(resolved(load_scenario(name)), ensure_ascii=False))
    locked = LOCK[name]
    changed = sorted(f"{section}.{key}" for section in locked for key in _keys(locked[section])
                     if _at(now, section, key) != _at(locked, section, key))
    assert now == locked, f"{name}: {', '.join(changed) or 'sections'} changed; `make references` rewrites the lock"


def _keys(value):
    return list(value) if isinstance(value, dict) else [None]


def _at(table, section, key):
    value = table.get(section)
    return value if key is None or not isinstance(value, dict) else value.get(key)
