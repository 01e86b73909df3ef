"""The packages' dependencies run one way (README "Where the code is"): the blocks' packages import nothing of
fmus/ or orchestrator/, and each part of orchestrator/ imports only the parts below it, every import counted,
those inside functions too."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: orchestrator's parts from the ground up; a module may import its own part and those before it
PARTS = (("runtypes", "paths", "interrupt", "external"), ("evaluation",), ("config",), ("engines",), ("run",),
         ("output",), ("studies",), ("cli", "__main__", "__init__"))


def part_of(module: str) -> int:
    """The index in PARTS of a module of orchestrator, named as 'orchestrator.config.ssp'."""
    name = module.split(".")[1] if "." in module else "__init__"
    return next(i for i, names in enumerate(PARTS) if name in names)


def imports(source: str, package: str) -> list[tuple[str, int]]:
    """Every module ``source``, a module of ``package``, imports, absolute, with its line."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                target = ".".join([*parts[:len(parts) - node.level + 1], *([node.module] if node.module else [])])
            else:
                target = node.module
            if node.module:
                found.append((target, node.lineno))
            else:  # `from .. import x`: x is a module
                found += [(f"{target}.{alias.name}", node.lineno) for alias in node.names]
    return found


def is_orchestrator_module(name: str) -> bool:
    parts = name.split(".")
    return parts[0] == "orchestrator" and len(parts) > 1 and (
        (ROOT / "orchestrator" / parts[1]).is_dir() or (ROOT / "orchestrator" / f"{parts[1]}.py").exists())


def upward_imports(module: str, source: str) -> list[str]:
    """The imports of orchestrator's ``module`` that reach a part above its own."""
    package = module if module.endswith("__init__") else module.rpartition(".")[0]
    package = package.removesuffix(".__init__")
    return [f"{module}:{line} imports {name}" for name, line in imports(source, package)
            if is_orchestrator_module(name) and part_of(name) > part_of(module)]


def modules(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def module_name(path: Path) -> str:
    return ".".join(path.relative_to(ROOT).with_suffix("").parts)


@pytest.mark.parametrize("package", ["plant", "motor", "controller"])
def test_a_block_imports_nothing_of_the_fmus_or_the_orchestrator(package):
    wrong = [f"{module_name(path)}:{line} imports {name}" for path in modules(package)
             for name, line in imports(path.read_text(encoding="utf-8"), module_name(path).rpartition(".")[0])
             if name.split(".")[0] in ("fmus", "orchestrator")]
    assert not wrong, wrong


def test_each_part_of_the_orchestrator_imports_only_the_parts_below_it():
    wrong = [line for path in modules("orchestrator")
             for line in upward_imports(module_name(path), path.read_text(encoding="utf-8"))]
    assert not wrong, wrong


def test_the_check_finds_an_import_that_runs_up():
    """An engine that imports a study, inside a function, is found; one that imports the run types is not."""
    source = "from ..runtypes import Setup\n\n\ndef f():\n    from ..studies import sweeps\n"
    assert upward_imports("orchestrator.engines.batch", source) == [
        "orchestrator.engines.batch:5 imports orchestrator.studies"]
    assert upward_imports("orchestrator.studies.sweeps", source) == []
