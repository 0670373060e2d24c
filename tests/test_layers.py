"""The house's layering: one folder a layer, each importing only the layers below it, no
import circle; numba code only in the kernels package, which imports only itself and the jit
policy; the output registry is the one source of column names."""

import ast
import importlib
import pkgutil
import re
from pathlib import Path

import numba
import pytest

import bladestrike
import bladestrike.kernels
from bladestrike.outputs import COLUMNS, PROBABILITY_COLUMNS, STRIKE_COLUMNS, markdown_table
from limits import COMPILE_TIMEOUT

PACKAGE = Path(bladestrike.__file__).parent
ROOT = Path(__file__).resolve().parents[1]

#: The layers from the bottom: a module imports modules of lower layers and of its own
#: folder only. The package's __init__ and __main__ are the front door above them all.
LAYERS = (("_version", "_jit", "validation", "atomic"), ("kernels",), ("outputs",),
          ("model",), ("strikes",), ("scene",), ("campaign",), ("risk",), ("commands",),
          ("__init__", "__main__"))
RANK = {part: rank for rank, parts in enumerate(LAYERS) for part in parts}


def _modules(path, prefix):
    return [importlib.import_module(prefix + m.name)
            for m in pkgutil.iter_modules([str(path)]) if m.name != "__main__"]


def _all_modules():
    # Every module of the package (dotted name, file), subpackages' __init__ included.
    found = [("bladestrike", PACKAGE / "__init__.py")]
    for info in pkgutil.walk_packages([str(PACKAGE)], "bladestrike."):
        if info.name.endswith("__main__"):
            found.append((info.name, PACKAGE / "__main__.py"))
            continue
        path = PACKAGE.joinpath(*info.name.split(".")[1:])
        found.append((info.name, path / "__init__.py" if info.ispkg else path.with_suffix(".py")))
    return found


def _imports(module):
    # (level, dotted name, imported names) of every import statement in the module's source.
    tree = ast.parse(Path(module.__file__).read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            yield node.level, node.module or "", [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield 0, a.name, []


def _package_imports(name, path):
    # The bladestrike modules that the module ``name`` at ``path`` imports, anywhere in it
    # (inside functions too), as dotted names; a name imported from a package counts as
    # that package's submodule when it is one.
    is_package = path.name == "__init__.py"
    parts = name.split(".") if is_package else name.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = parts[:len(parts) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if not target.startswith("bladestrike"):
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                stem = PACKAGE.joinpath(*sub.split(".")[1:])
                found.add(sub if stem.with_suffix(".py").exists() or stem.is_dir() else target)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("bladestrike"))
    return found - {name}


def _layer(name):
    # The layer of a dotted module name: its first part below the package.
    parts = name.split(".")
    return RANK[parts[1] if len(parts) > 1 else "__init__"]


@pytest.mark.parametrize("name, path", _all_modules(), ids=lambda v: str(v))
def test_a_module_imports_only_lower_layers_and_its_own_folder(name, path):
    mine = _layer(name)
    folder = name.split(".")[1] if name.count(".") >= 1 else None
    for target in _package_imports(name, path):
        if target == "bladestrike":
            assert name.split(".")[-1] in ("__init__", "__main__") or name == "bladestrike", \
                f"{name} imports the package root (pulls in numba); import its module"
            continue
        theirs = _layer(target)
        same_folder = folder is not None and target.split(".")[1] == folder
        assert theirs < mine or (same_folder and RANK[folder] == mine), (name, target)


def test_no_import_circle():
    graph = {name: _package_imports(name, path) for name, path in _all_modules()}
    # A package's __init__ re-exports its modules: an edge into a package means its
    # __init__, which the graph holds under the package's name.
    state = {}

    def visit(node, trail):
        state[node] = "open"
        for nxt in graph.get(node, ()):
            if state.get(nxt) == "open":
                raise AssertionError(" -> ".join(trail[trail.index(nxt):] + [nxt]))
            if nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = "done"

    for node in graph:
        if node not in state:
            visit(node, [node])


def test_the_version_has_a_module_of_its_own():
    assert bladestrike.__version__ == importlib.import_module("bladestrike._version").__version__
    pyproject = (ROOT / "pyproject.toml").read_text()
    assert 'version = { attr = "bladestrike._version.__version__" }' in pyproject
    readers = [name for name, path in _all_modules() if "__version__" in path.read_text()
               and name not in ("bladestrike", "bladestrike._version")]
    for name, path in _all_modules():
        if name in readers:
            assert "from .._version import __version__" in path.read_text() or \
                "from ._version import __version__" in path.read_text(), name


def test_the_top_level_and_each_folder_stay_small():
    top = [m for m in pkgutil.iter_modules([str(PACKAGE)]) if not m.ispkg]
    assert len(top) <= 8, [m.name for m in top]
    for info in pkgutil.iter_modules([str(PACKAGE)]):
        if info.ispkg:
            inner = list(pkgutil.iter_modules([str(PACKAGE / info.name)]))
            assert len(inner) <= 15, (info.name, len(inner))


@pytest.mark.parametrize("module", _modules(PACKAGE / "kernels", "bladestrike.kernels."),
                         ids=lambda m: m.__name__)
def test_a_kernels_module_imports_only_kernels_and_the_jit_policy(module):
    for level, name, _ in _imports(module):
        if level == 0:
            assert not name.startswith("bladestrike"), (module.__name__, name)
            assert name.split(".")[0] in {"math", "numpy", "numba"}, (module.__name__, name)
        elif level == 1:
            continue                                  # a sibling in kernels/
        else:
            assert level == 2 and name == "_jit", (module.__name__, level, name)


@pytest.mark.parametrize("module", [importlib.import_module(name) for name, _ in _all_modules()
                                    if not name.startswith("bladestrike.kernels")
                                    and not name.endswith("__main__")],
                         ids=lambda m: m.__name__)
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


@pytest.mark.parametrize("page, begin, end, registry", [
    ("campaigns.md", "<!-- columns:begin -->", "<!-- columns:end -->", COLUMNS),
    ("campaigns.md", "<!-- strike-columns:begin -->", "<!-- strike-columns:end -->",
     STRIKE_COLUMNS),
    ("risk.md", "<!-- probability-columns:begin -->", "<!-- probability-columns:end -->",
     PROBABILITY_COLUMNS)])
def test_the_docs_column_tables_are_the_registry(page, begin, end, registry):
    text = (ROOT / "docs" / page).read_text()
    block = text[text.index(begin) + len(begin):text.index(end)].strip()
    assert block == markdown_table(registry)


_COMPILED = """
import importlib, json, pkgutil, warnings
import numba
import bladestrike.kernels
from bladestrike import PAPER_BEAM, rotating_solution, strike, strike_many
from bladestrike.commands.precompile import compile_kernels
sol = rotating_solution(PAPER_BEAM, 5, 5.0)
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    {call}
used = {{}}
for info in pkgutil.iter_modules(bladestrike.kernels.__path__):
    mod = importlib.import_module("bladestrike.kernels." + info.name)
    for name, d in vars(mod).items():
        if isinstance(d, numba.core.registry.CPUDispatcher) and d.signatures \\
                and d.py_func.__module__ == mod.__name__:
            used.setdefault(info.name, {{}})[name] = len(d.signatures)
print(json.dumps(used))
"""


def _compiled(call):
    # Kernels compiled (or loaded from the cache) by ``call`` in a fresh interpreter, per
    # kernels module: {kernel: number of compiled signatures}.
    import json
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", _COMPILED.format(call=call)],
                          capture_output=True, text=True, check=True,
                          timeout=COMPILE_TIMEOUT)
    return json.loads(done.stdout)


_MODEL_MODULES = {"restitution", "contact", "pulse", "sequence"}


def test_every_kernel_compiles_once_for_all_that_the_package_runs():
    # A second signature of a kernel is a second compilation (and a second copy in every
    # caller's library): a literal argument (0, True) or a read-only array where a
    # writable one is passed elsewhere is enough to make one.
    used = _compiled("compile_kernels()")
    assert {"batch", "restitution", "contact", "pulse", "sequence", "peak"} <= set(used)
    twice = {(m, k): c for m, kernels in used.items() for k, c in kernels.items() if c > 1}
    assert not twice


@pytest.mark.parametrize("call", ["strike(sol, 4.0, 0.1, 0.5)",
                                  "strike_many(sol, [1.0] * 500, 0.1, 0.5)"])
def test_a_restitution_strike_or_batch_compiles_no_other_model(call):
    used = set(_compiled(call))
    assert "batch" in used and used & _MODEL_MODULES == {"restitution"}


def test_no_kernel_uses_the_parallel_back_end():
    # numba's parallel back end costs seconds of compilation a kernel: the strike batch's
    # stages and the sequence kernel are serial kernels that the Python layer runs on
    # threads.
    for module in _modules(PACKAGE / "kernels", "bladestrike.kernels."):
        for name, value in vars(module).items():
            if isinstance(value, numba.core.registry.CPUDispatcher):
                assert not value.targetoptions.get("parallel"), (module.__name__, name)


@pytest.mark.parametrize("model, other", [("contact", "pulse"), ("pulse", "contact")])
def test_a_contact_or_pulse_strike_compiles_neither_the_other_nor_the_sequence(model, other):
    used = _compiled(f"strike(sol, 4.0, 0.1, 0.5, impact={model!r})")
    assert model in used and other not in used and "sequence" not in used
    assert "restitution" not in used


def test_every_kernel_cache_is_stamped_with_the_digest_of_all_kernel_sources(tmp_path):
    # numba keeps a cache entry while its own file is unchanged, though the entry holds
    # the code of callees in other files (bladestrike._jit): every kernel's stamp is the
    # digest of all the kernels' sources, which an edit of any one of them changes.
    import shutil

    from bladestrike import _jit
    from bladestrike.kernels.peak import peak_abs

    package = Path(_jit.__file__).parent
    copy = tmp_path / "bladestrike"
    shutil.copytree(package / "kernels", copy / "kernels",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(package / "_jit.py", copy / "_jit.py")
    assert _jit.source_digest(copy) == _jit.SOURCE_DIGEST
    callee = copy / "kernels" / "free_response.py"
    callee.write_text(callee.read_text() + "\n# an edit of a callee only\n")
    assert _jit.source_digest(copy) != _jit.SOURCE_DIGEST
    assert peak_abs._cache._impl._locator.get_source_stamp() == _jit.SOURCE_DIGEST

    def elsewhere(x):      # a function outside the package keeps numba's own stamp
        return x

    other = numba.njit(cache=True)(elsewhere)
    assert not getattr(type(other._cache._impl._locator), "bladestrike", False)
