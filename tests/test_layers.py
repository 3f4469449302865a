"""The import layers: design < plants < studies < reports, and studies never import each other.

Read from the source with :mod:`ast` (nothing is imported), so a violation is
found even in a function-level import.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDER = {"design": "arcsec.design", "plants": "arcsec.plants", "studies": "arcsec.studies",
          "reports": "arcsec.reports"}


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = [FOLDER[rel.parts[0]], *rel.parts[1:]]
    return ".".join(parts).removesuffix(".__init__")


def _imports(path: Path) -> set[str]:
    """Every module a file imports (absolute names; relative imports resolved)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    here = _module_name(path).split(".")
    if path.name != "__init__.py":
        here = here[:-1]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(here[: len(here) - node.level + 1] + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)
    return found


def _files(folder: str) -> list[Path]:
    return sorted((ROOT / folder).rglob("*.py"))


@pytest.mark.parametrize("folder, forbidden", [
    ("design", ("arcsec.plants", "arcsec.studies", "arcsec.reports", "plants", "studies",
                "reports")),
    ("plants", ("arcsec.studies", "arcsec.reports", "studies", "reports")),
    ("studies", ("arcsec.reports", "reports")),
])
def test_no_module_imports_a_higher_layer(folder, forbidden):
    bad = [(p.relative_to(ROOT).as_posix(), name) for p in _files(folder)
           for name in _imports(p)
           if any(name == f or name.startswith(f + ".") for f in forbidden)]
    assert not bad, bad


def _study_modules() -> dict[str, Path]:
    from arcsec.studies.registry import STUDIES

    return {m.__name__: Path(m.__file__) for m in STUDIES.values()}


def test_no_study_imports_another_study_or_the_runner():
    studies = _study_modules()
    bad = []
    for name, path in studies.items():
        imported = _imports(path)
        others = {s for s in studies if s != name and s in imported}
        runner = {i for i in imported if i.startswith("arcsec.studies.framework.runner")}
        if others or runner:
            bad.append((name, sorted(others | runner)))
    assert not bad, bad


def test_studies_run_after_the_studies_they_read():
    from arcsec.studies.registry import STUDIES

    order = list(STUDIES)
    for name, module in STUDIES.items():
        for dep in getattr(module, "DEPENDS", ()):
            assert dep in STUDIES and order.index(dep) < order.index(name), (name, dep)
