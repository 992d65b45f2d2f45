"""The packages' structure: no private names across modules, no import cycles within a package.

The checker reads every module of :data:`PACKAGES` with :mod:`ast` and
imports none of them. It reports two kinds of finding, each with its module,
line and name:

private import
    A module imports a name that starts with a single underscore from another
    module of these packages (``from dem_cases.runner import _helper``, or
    ``import model._validate`` from outside ``model``). Such imports count
    wherever they stand, inside a function too: moving the import into the
    function that needs it hides the private name, it does not make it
    public. A package may import its own private submodules
    (``from model import _validate`` in ``model.cli``), and a module is free
    to use its own private names.
import cycle
    Within one top-level package (``drumflow`` with its ``campaign`` and
    ``report``, ``dem_cases``, ...), the graph of the imports between its
    modules has a cycle. Only module-level imports count: those that run when
    the module is imported, in ``if`` and ``try`` blocks and class bodies
    too. An import inside a function runs when the function is called, after
    both modules are loaded, so it may break a cycle on purpose. Imports
    under ``if TYPE_CHECKING:`` never run and do not count either.
    ``from pkg import name`` is an arrow to the submodule ``pkg.name`` when
    there is one, else to ``pkg`` itself (its ``__init__``); ``import a.b``
    is an arrow to ``a.b``. The arrow a submodule has to its parent package
    by being imported is no arrow: Python runs the parent first.

A finding that is too large to fix in a small change is listed in
:data:`ALLOWED` with why, so that only a new one fails the test.
"""

import ast
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("dem_cases", "postproc", "model", "drumflow", "drumflow_base")

ALLOWED: dict[str, str] = {
    # Finding.key (e.g. "private: a.b imports _c from a.d", "cycle: a.b a.c") -> one line on why it stays.
    # Empty: the one private import (dem_cases.fills took runner._stream_run) and the deck -> fills -> runner
    # -> deck loop (closed by an import of fills.fill_key inside deck.derive) were fixed, not allowed.
}


@dataclass(frozen=True)
class Finding:
    """One structure problem: `key` names it without line numbers, `text` says where."""

    key: str
    text: str


@dataclass(frozen=True)
class _Import:
    target: str  # the module imported from, resolved to an absolute dotted name
    names: tuple[str, ...]  # the names of a ``from`` import; () for ``import x``
    line: int
    module_level: bool


def module_sources(root: Path = REPO, packages=PACKAGES) -> dict[str, tuple[str, bool]]:
    """Every module of `packages` under `root`: dotted name -> (source text, is a package)."""
    sources = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            if "__pycache__" in path.parts:
                continue
            parts = list(path.relative_to(root).with_suffix("").parts)
            is_package = parts[-1] == "__init__"
            if is_package:
                parts.pop()
            sources[".".join(parts)] = (path.read_text(encoding="utf-8"), is_package)
    return sources


def _is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(module: str, is_package: bool, tree: ast.Module) -> list[_Import]:
    package = module if is_package else module.rpartition(".")[0]
    found = []

    def visit(node: ast.AST, module_level: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.Import):
                found.extend(_Import(alias.name, (), child.lineno, module_level) for alias in child.names)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[:len(base) - (child.level - 1)]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module
                found.append(_Import(target, tuple(alias.name for alias in child.names), child.lineno,
                                     module_level))
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                visit(child, False)
            elif isinstance(child, ast.If) and _is_type_checking(child.test):
                for statement in child.body:
                    visit(ast.Module(body=[statement], type_ignores=[]), False)
                for statement in child.orelse:
                    visit(ast.Module(body=[statement], type_ignores=[]), module_level)
            else:
                visit(child, module_level)

    visit(tree, True)
    return found


def _top(name: str) -> str:
    return name.partition(".")[0]


def _in_own_package(importer: str, owner: str) -> bool:
    """Whether `importer` lies in the package `owner` whose private submodule it imports."""
    return importer == owner or importer.startswith(owner + ".")


def check(sources: dict[str, tuple[str, bool]]) -> list[Finding]:
    """The private imports and the import cycles of `sources` (see :func:`module_sources`)."""
    findings = []
    edges: dict[str, dict[str, int]] = {module: {} for module in sources}
    for module, (text, is_package) in sources.items():
        tree = ast.parse(text, filename=module)
        for imp in _imports(module, is_package, tree):
            if imp.target not in sources and not any(imp.target.startswith(m + ".") for m in sources):
                continue  # outside these packages
            parts = imp.target.split(".")
            for i, part in enumerate(parts):  # a private module on the way: import a._b, from a._b import c
                owner = ".".join(parts[:i])
                if _is_private(part) and not _in_own_package(module, owner):
                    findings.append(Finding(f"private: {module} imports {imp.target}",
                                            f"{module}:{imp.line}: imports private {imp.target}"))
                    break
            targets = []
            for name in imp.names:
                submodule = f"{imp.target}.{name}"
                if submodule in sources:
                    targets.append(submodule)
                    private = _is_private(name) and not _in_own_package(module, imp.target)
                else:
                    targets.append(imp.target)
                    private = _is_private(name) and imp.target != module
                if private:
                    findings.append(Finding(f"private: {module} imports {name} from {imp.target}",
                                            f"{module}:{imp.line}: from {imp.target} import {name}"))
            if not imp.names:
                targets.append(imp.target)
            if not imp.module_level:
                continue
            for target in targets:
                if target in sources and target != module and _top(target) == _top(module):
                    edges[module].setdefault(target, imp.line)
    findings.extend(_cycles(edges))
    return findings


def _cycles(edges: dict[str, dict[str, int]]) -> list[Finding]:
    """One cycle through each strongly connected set of modules (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components = []

    def connect(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(edges[node]):
            if nxt not in index:
                connect(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.add(member)
                if member == node:
                    break
            if len(component) > 1:
                components.append(component)

    for node in sorted(edges):
        if node not in index:
            connect(node)
    findings = []
    for component in components:
        path = _cycle_in(min(component), component, edges)
        arrows = " -> ".join(path + [path[0]])
        where = ", ".join(f"{a}:{edges[a][b]} imports {b}" for a, b in zip(path, path[1:] + path[:1]))
        findings.append(Finding(f"cycle: {' '.join(sorted(component))}", f"import cycle {arrows} ({where})"))
    return findings


def _cycle_in(start: str, component: set[str], edges: dict[str, dict[str, int]]) -> list[str]:
    """A shortest cycle from `start` back to itself within `component` (breadth first)."""
    came_from = {start: None}
    queue = [start]
    while queue:
        node = queue.pop(0)
        for nxt in sorted(edges[node]):
            if nxt == start:
                path = [node]
                while came_from[path[-1]] is not None:
                    path.append(came_from[path[-1]])
                return path[::-1]
            if nxt in component and nxt not in came_from:
                came_from[nxt] = node
                queue.append(nxt)
    raise AssertionError(f"no cycle through {start}")  # pragma: no cover - a component has one


def test_no_private_imports_and_no_cycles():
    sources = module_sources()
    assert len(sources) > 60 and {"dem_cases.runner", "drumflow.campaign.cases", "model._validate"} <= set(sources)
    findings = check(sources)
    new = [finding.text for finding in findings if finding.key not in ALLOWED]
    assert not new, "structure findings (fix them, or list them in ALLOWED with why):\n" + "\n".join(new)


def test_every_allowed_finding_is_still_there():
    keys = {finding.key for finding in check(module_sources())}
    stale = sorted(set(ALLOWED) - keys)
    assert not stale, "fixed: remove from ALLOWED:\n" + "\n".join(stale)


def test_the_checker_finds_a_private_import_and_a_cycle():
    sources = {
        "pkg": ("", True),
        "pkg.a": ("from pkg.b import _helper\n", False),
        "pkg.b": ("import pkg.c\n", False),
        "pkg.c": ("from pkg import a\n", False),
        "pkg.d": ("def later():\n    from pkg.e import thing\n", False),
        "pkg.e": ("from pkg.d import later\n", False),
        "pkg.f": ("from pkg import _private_module\n", False),
        "pkg.h": ("def hidden():\n    from pkg.b import _helper\n", False),
        "pkg._private_module": ("", False),
        "other": ("", True),
        "other.g": ("from pkg import _private_module\nimport pkg._private_module\n", False),
    }
    texts = [finding.text for finding in check(sources)]
    assert "pkg.a:1: from pkg.b import _helper" in texts
    assert "import cycle pkg.a -> pkg.b -> pkg.c -> pkg.a (pkg.a:1 imports pkg.b, pkg.b:1 imports pkg.c, " \
           "pkg.c:1 imports pkg.a)" in texts
    assert "other.g:1: from pkg import _private_module" in texts
    assert "other.g:2: imports private pkg._private_module" in texts
    assert "pkg.h:2: from pkg.b import _helper" in texts  # in a function too
    assert len(texts) == 5, texts  # pkg.d -> pkg.e is broken by a function-level import; pkg.f is inside pkg
