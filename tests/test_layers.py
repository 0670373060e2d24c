"""The house's layering: numba code only in the kernels package, which imports only itself
and the jit policy; the output registry is the one source of column names."""

import ast
import importlib
import pkgutil
import re
from pathlib import Path

import numba
import pytest

import bladestrike
import bladestrike.kernels
from bladestrike.outputs import COLUMNS, STRIKE_COLUMNS, markdown_table

PACKAGE = Path(bladestrike.__file__).parent
ROOT = Path(__file__).resolve().parents[1]


def _modules(path, prefix):
    return [importlib.import_module(prefix + m.name)
            for m in pkgutil.iter_modules([str(path)]) if m.name != "__main__"]


def _imports(module):
    # (level, dotted name) of every import statement in the module's source.
    tree = ast.parse(Path(module.__file__).read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            yield node.level, node.module or "", [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield 0, a.name, []


@pytest.mark.parametrize("module", _modules(PACKAGE / "kernels", "bladestrike.kernels."),
                         ids=lambda m: m.__name__)
def test_a_kernels_module_imports_only_kernels_and_the_jit_policy(module):
    for level, name, names in _imports(module):
        if level == 0:
            assert not name.startswith("bladestrike"), (module.__name__, name)
            assert name.split(".")[0] in {"math", "numpy", "numba"}, (module.__name__, name)
        elif level == 1:
            continue                                  # a sibling in kernels/
        else:
            assert level == 2 and name == "_jit", (module.__name__, level, name)


@pytest.mark.parametrize("module", _modules(PACKAGE, "bladestrike."), ids=lambda m: m.__name__)
def test_no_model_module_holds_jitted_code(module):
    for name, value in vars(module).items():
        if isinstance(value, numba.core.registry.CPUDispatcher):
            assert value.py_func.__module__.startswith("bladestrike.kernels."), \
                (module.__name__, name, value.py_func.__module__)


def test_no_packed_array_is_read_by_position_outside_the_layouts():
    # The packed parameter arrays are read by their named fields (kernels/layouts.py).
    pattern = re.compile(r"\b(model|impact|follow|contact|pulse|params)\[\s*\d")
    offenders = [f"{p.relative_to(PACKAGE)}:{i}" for p in PACKAGE.rglob("*.py")
                 for i, line in enumerate(p.read_text().splitlines(), 1)
                 if pattern.search(line)]
    assert not offenders


@pytest.mark.parametrize("begin, end, registry", [
    ("<!-- columns:begin -->", "<!-- columns:end -->", COLUMNS),
    ("<!-- strike-columns:begin -->", "<!-- strike-columns:end -->", STRIKE_COLUMNS)])
def test_the_docs_column_tables_are_the_registry(begin, end, registry):
    text = (ROOT / "docs" / "campaigns.md").read_text()
    block = text[text.index(begin) + len(begin):text.index(end)].strip()
    assert block == markdown_table(registry)
