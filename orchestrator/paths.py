"""Where the orchestrator's files are: its package data (scenarios, system files, templates) and the
checkout around it (docs/, tests/ and build/ of a clone; an installed package has none of these)."""

from pathlib import Path

#: the orchestrator package's folder
PACKAGE = Path(__file__).resolve().parent
#: the folder that holds the project's packages: a clone's root (site-packages for an installed package)
PROJECT_ROOT = PACKAGE.parent
#: the shipped scenarios (TOML)
SCENARIO_DIR = PACKAGE / "scenarios"
#: the shipped SSP system descriptions (.ssd)
SYSTEM_DIR = PACKAGE / "systems"
#: templates of generated sources
TEMPLATE_DIR = PACKAGE / "templates"
