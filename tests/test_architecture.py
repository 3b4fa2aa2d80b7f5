"""The architecture holds on the real code: the floors' import contracts, no private name
imported across modules, a public API declared with ``__all__`` in every module (docs/api.md,
docs/architecture.md)."""

from __future__ import annotations

import ast
import importlib
import pkgutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from project_modules import PACKAGES, import_quietly, project_modules

import kg

ROOT = Path(__file__).resolve().parent.parent
PYPROJECT = ROOT / "pyproject.toml"


def _source(module: str) -> Path:
    spec = importlib.util.find_spec(module)
    assert spec is not None and spec.origin is not None, module
    return Path(spec.origin)


MODULES = project_modules()


def test_the_import_contracts_hold(capsys):
    """import-linter over the real import graph: the floors, perception below grounding,
    grounding pure, no cycles (`lint-imports` prints the offending chain)."""
    from importlinter.cli import lint_imports

    status = lint_imports(config_filename=str(PYPROJECT), no_cache=True, no_logo=True)
    out = capsys.readouterr().out
    assert status == 0, out


def _contract(contract_id: str) -> dict:
    config = tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))["tool"]["importlinter"]
    return next(c for c in config["contracts"] if c["id"] == contract_id)


def _layer_members(contract: dict) -> set[str]:
    return {
        part.strip() for layer in contract["layers"] for part in layer.replace(":", "|").split("|")
    }


def test_every_part_of_kg_stands_on_a_floor():
    """A new sub-package or top-level module of ``kg`` (or of ``kg.grounding``) must be given
    its floor in the contracts, or the layer contract would not check it."""
    floors = _layer_members(_contract("floors"))
    children = {f"kg.{m.name}" for m in pkgutil.iter_modules(kg.__path__)}
    assert children - floors == set()
    grounding = importlib.import_module("kg.grounding")
    grounding_floors = _layer_members(_contract("grounding-floors"))
    children = {f"kg.grounding.{m.name}" for m in pkgutil.iter_modules(grounding.__path__)}
    assert children - grounding_floors == set()


def _is_module(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:  # a name inside a module, not a module
        return False


def _private_imports(module: str) -> list[str]:
    """``from X import _name`` (or of a module ``X._m``), or ``X._name`` of an imported module
    ``X``, where X is another module of the project: a private name used outside the module
    that owns it."""
    path = _source(module)
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found = []
    tree = ast.parse(path.read_text(encoding="utf-8"))
    modules_bound: dict[str, str] = {}  # local name -> project module it is bound to
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] in PACKAGES and alias.asname:
                    modules_bound[alias.asname] = alias.name
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            for alias in node.names:
                full = f"{node.module}.{alias.name}"
                if node.module.split(".")[0] in PACKAGES and _is_module(full):
                    modules_bound[alias.asname or alias.name] = full
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in modules_bound
            and node.attr.startswith("_")
            and not node.attr.startswith("__")
            and modules_bound[node.value.id] != module
        ):
            owner = modules_bound[node.value.id]
            found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {owner}.{node.attr}")
    for node in ast.walk(tree):
        if not isinstance(node, ast.ImportFrom):
            continue
        if node.level:
            base = package.split(".")[: len(package.split(".")) - node.level + 1]
            source = ".".join(base + ([node.module] if node.module else []))
        else:
            source = node.module or ""
        if source.split(".")[0] not in PACKAGES or source == module:
            continue
        private_module = any(part.startswith("_") for part in source.split("."))
        for alias in node.names:
            if private_module or alias.name.startswith("_"):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {source}.{alias.name}")
    return found


def test_no_private_name_is_imported_across_modules():
    found = [hit for module in MODULES for hit in _private_imports(module)]
    assert found == []


@pytest.mark.parametrize("module", MODULES)
def test_every_module_declares_its_public_api(module):
    """``__all__`` is declared and names only what the module really has."""
    mod = import_quietly(module)
    assert hasattr(mod, "__all__"), f"{module} declares no __all__"
    missing = [name for name in mod.__all__ if not hasattr(mod, name)]
    assert missing == []
    assert len(set(mod.__all__)) == len(mod.__all__)


@pytest.mark.parametrize(
    "package", ["kg", "perception", "kg.synthetic", "perception.tabletop", "perception.floorplan"]
)
def test_lazy_facades_point_at_the_defining_module(package):
    """A lazy façade's table names the module each export is defined in (so the table cannot
    drift into re-exporting a re-export)."""
    mod = importlib.import_module(package)
    table = mod._EXPORTS
    assert sorted(table) == sorted(n for n in mod.__all__ if n != "__version__")
    for name, module in table.items():
        value = getattr(mod, name)
        defined_in = getattr(value, "__module__", None)
        if defined_in is not None:
            assert defined_in == module, (name, defined_in)


@pytest.mark.parametrize(
    "package", ["kg", "perception", "kg.synthetic", "perception.tabletop", "perception.floorplan"]
)
def test_no_export_of_a_lazy_facade_is_shadowed_by_a_submodule(package):
    """Importing ``package.x`` sets the attribute ``x`` to the submodule, which would then hide
    an export named ``x`` from the façade's ``__getattr__``."""
    mod = importlib.import_module(package)
    submodules = {m.name for m in pkgutil.iter_modules(mod.__path__)}
    assert submodules & set(mod.__all__) == set()


def test_the_deprecated_generator_command_still_runs_and_says_so():
    """``python -m perception.synthetic_rgbd`` (the 0.1 README's command) runs the generator
    that moved to ``kg.synthetic.rgbd``, with a DeprecationWarning, until 0.3."""
    out = subprocess.run(
        [
            sys.executable,
            "-W",
            "always::DeprecationWarning",
            "-m",
            "perception.synthetic_rgbd",
            "-h",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert "usage:" in out.stdout
    assert "use `python -m kg.synthetic.rgbd`" in out.stderr
