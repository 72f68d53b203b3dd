"""The type stub python/mrsfd/_core.pyi describes the compiled module exactly."""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

import mrsfd
import pytest
from mrsfd import _core
from mrsfd.model import FilmModel
from mrsfd.simulation import Initial, Method

STUB = Path(mrsfd.__file__).with_name("_core.pyi")


def _stub_definitions() -> dict[str, ast.AST]:
    tree = ast.parse(STUB.read_text(encoding="utf-8"))
    out: dict[str, ast.AST] = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out[node.name] = node
        elif isinstance(node, ast.Assign):
            for target in node.targets:
                if isinstance(target, ast.Name):
                    out[target.id] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = node
    return {name: node for name, node in out.items() if not name.startswith("_")}


def _public(module) -> set[str]:
    names = getattr(module, "__all__", None) or dir(module)
    return {n for n in names if not n.startswith("_")}


def test_every_public_name_of_the_core_is_in_the_stub_and_back():
    stub = set(_stub_definitions())
    core = _public(_core)
    assert core - stub == set(), "in _core but missing from _core.pyi"
    assert stub - core == set(), "in _core.pyi but not in _core"


def test_exceptions_have_the_stubbed_hierarchy():
    assert issubclass(_core.InvalidInputError, _core.MrsfdError)
    assert issubclass(_core.InvalidInputError, ValueError)
    assert issubclass(_core.ContactError, _core.MrsfdError)
    assert issubclass(_core.SolverError, _core.MrsfdError)
    for node in _stub_definitions().values():
        if isinstance(node, ast.ClassDef):
            bases = {ast.unparse(b) for b in node.bases}
            actual = {b.__name__ for b in getattr(_core, node.name).__bases__ if b is not object}
            assert bases == actual, node.name


@pytest.mark.parametrize(
    "name",
    sorted(n for n, node in _stub_definitions().items() if isinstance(node, ast.FunctionDef)),
)
def test_function_parameters_match(name):
    node = _stub_definitions()[name]
    assert isinstance(node, ast.FunctionDef)
    try:
        signature = inspect.signature(getattr(_core, name))
    except (TypeError, ValueError):
        pytest.skip(f"_core.{name} has no introspectable signature")
    stub_params = [a.arg for a in node.args.args]
    assert list(signature.parameters) == stub_params
    stub_defaults = [ast.literal_eval(d) for d in node.args.defaults]
    core_defaults = [
        p.default for p in signature.parameters.values() if p.default is not inspect.Parameter.empty
    ]
    assert core_defaults == stub_defaults


def test_public_api_reexports_the_core_errors():
    assert mrsfd.MrsfdError is _core.MrsfdError
    assert mrsfd.InvalidInputError is _core.InvalidInputError
    assert mrsfd.ContactError is _core.ContactError
    assert mrsfd.SolverError is _core.SolverError


def test_public_api_names():
    for name in mrsfd.__all__:
        assert hasattr(mrsfd, name), name


def _allowed_names(call) -> set[str]:
    """The quoted names the core lists as allowed when it refuses a bogus one."""
    with pytest.raises(_core.InvalidInputError) as info:
        call()
    return set(re.findall(r'"([a-z0-9_]+)"', str(info.value).split("allowed", 1)[1]))


def test_python_enums_are_the_core_variants():
    """Types in Python, names in the core: the two sets of names must stay the same."""
    model = _core.default_model()
    model["damper"]["film_model"] = "bogus"
    assert _allowed_names(lambda: _core.validate_model(model)) == {m.value for m in FilmModel}
    assert _allowed_names(lambda: _core.validate_options({"method": "bogus"})) == {
        m.value for m in Method
    }
    assert _allowed_names(lambda: _core.validate_options({"initial": "bogus"})) == {
        m.value for m in Initial
    }
    for method in Method:
        _core.validate_options({"method": method.value})


def test_the_lazy_exports_and_the_type_checking_imports_agree():
    """``mrsfd/__init__.py`` names each public object twice: for loading on first use
    (``_EXPORTS``) and for type checkers; the two lists must be the same."""
    tree = ast.parse(Path(mrsfd.__file__).read_text(encoding="utf-8"))
    blocks = [
        node
        for node in tree.body
        if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING"
    ]
    assert len(blocks) == 1
    imported = {
        (node.module, alias.name)
        for node in blocks[0].body
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
    }
    assert imported == set((module, name) for name, module in mrsfd._EXPORTS.items())


def test_every_submodule_loads_on_attribute_access():
    # cli is a package since it was split (python/mrsfd/cli/), and loads as when it was a file.
    files = {p.stem for p in Path(mrsfd.__file__).parent.glob("*.py")} | {"cli"}
    assert {f for f in files if not f.startswith("_")} == mrsfd._SUBMODULES
    for name in sorted(mrsfd._SUBMODULES):
        assert getattr(mrsfd, name).__name__ == f"mrsfd.{name}"
