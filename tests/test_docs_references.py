"""The docs and docstrings name what exists: every module of the package is in the layout
tree of docs/python.md (and every entry there is a module), every dotted
``bladestrike.module.name`` resolves, every repository path names a file, and no function of
the package is longer than MAX_CODE_LINES lines of code."""

import ast
import importlib
import io
import re
import tokenize
from pathlib import Path

import pytest

import bladestrike

PACKAGE = Path(bladestrike.__file__).parent
ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]
SOURCES = sorted(PACKAGE.rglob("*.py"))
#: Longest function, in lines that hold code (docstrings, comments and blank lines not
#: counted).
MAX_CODE_LINES = 80


def _layout_entries():
    # Paths (relative to src/bladestrike) of the files in docs/python.md's layout tree.
    text = (ROOT / "docs" / "python.md").read_text()
    block = text[text.index("<!-- layout:begin -->"):text.index("<!-- layout:end -->")]
    found, folders = set(), []
    for line in block.splitlines():
        m = re.match(r"^([│ ]*)[├└]── (\S+)", line)
        if not m:
            continue
        depth = len(m.group(1)) // 4
        name = m.group(2)
        folders = folders[:depth]
        if name.endswith("/"):
            folders.append(name.rstrip("/"))
        else:
            found.add("/".join(folders + [name]))
    return found


def test_the_layout_tree_lists_every_module_and_only_modules():
    listed = _layout_entries()
    modules = {str(p.relative_to(PACKAGE)) for p in SOURCES
               if p.name != "__init__.py" or p.parent == PACKAGE}
    assert listed == modules, (sorted(modules - listed), sorted(listed - modules))


def _resolves(dotted):
    # Whether ``bladestrike.a.b.c`` is a module or an attribute chain below one.
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        for name in parts[k:]:
            if not hasattr(obj, name):
                return False
            obj = getattr(obj, name)
        return True
    return False


#: Dotted names that are not modules or objects: Parquet metadata keys.
_METADATA = re.compile(r"bladestrike\.(version|scene|seed|strikes|sampler|exposure|modal_model)$")


@pytest.mark.parametrize("path", DOCS + SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_dotted_reference_resolves(path):
    text = path.read_text()
    if path.name == "python.md":            # its table of what moved names the old paths
        text = text[:text.index("### What moved")] + text[text.index("### Where to make"):]
    names = set(re.findall(r"(?<![\w/.])bladestrike(?:\.[A-Za-z_]\w*)+", text))
    missing = sorted(n for n in names if not _METADATA.match(n) and not _resolves(n))
    assert not missing


_PATH = re.compile(r"(?<![\w/.-])((?:src|tests|docs|benchmarks|campaigns|\.ci)/[\w./-]*\w)")


@pytest.mark.parametrize("path", DOCS + SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_repository_path_exists(path):
    # A path from the repository's root, or a kernels/ model/ ... path inside the package.
    text = path.read_text()
    missing = [p for p in set(_PATH.findall(text)) if not (ROOT / p).exists()]
    inner = re.findall(r"(?<![\w/.-])((?:kernels|model|strikes|scene|campaign|risk|commands)"
                       r"/\w+\.py)", text)
    missing += [p for p in set(inner) if not (PACKAGE / p).exists()]
    assert not sorted(missing)


@pytest.mark.parametrize("page", DOCS, ids=lambda p: p.name)
def test_every_relative_link_of_the_docs_exists(page):
    links = re.findall(r"\]\(([^)#:\s]+)(?:#[^)]*)?\)", page.read_text())
    assert not [link for link in links if not (page.parent / link).exists()]


def _code_lines(source, node):
    # The lines of ``node`` that hold code: not blank, not a comment, not a docstring.
    docs = set()
    for n in ast.walk(node):
        body = getattr(n, "body", None)
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and body \
                and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                and isinstance(body[0].value.value, str):
            docs.update(range(body[0].lineno, body[0].end_lineno + 1))
    lines = set()
    skip = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
            tokenize.ENDMARKER}
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type not in skip:
            lines.update(line for line in range(tok.start[0], tok.end[0] + 1)
                         if node.lineno <= line <= node.end_lineno and line not in docs)
    return len(lines)


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_function_is_longer_than_the_limit(path):
    source = path.read_text()
    long = [(n.name, _code_lines(source, n)) for n in ast.walk(ast.parse(source))
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
            and _code_lines(source, n) > MAX_CODE_LINES]
    assert not long
