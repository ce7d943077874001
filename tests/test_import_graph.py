"""The package's import graph: no cycle (counting imports inside functions
and under TYPE_CHECKING) and no import of another module's private name."""

import ast

from impact_drake.paths import REPO_ROOT

PACKAGE = REPO_ROOT / "impact_drake"


def _modules():
    modules = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(REPO_ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        modules[name] = path
    return modules


def _imports(name, path, modules):
    """(imported module, imported name) pairs of module `name`, anywhere in it."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[:len(package.split(".")) - node.level + 1]
                                + ([node.module] if node.module else []))
            if base.startswith("impact_drake"):
                for alias in node.names:
                    full = f"{base}.{alias.name}"
                    yield (full if full in modules else base), alias.name
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("impact_drake"):
                    yield alias.name, None


def _graph():
    modules = _modules()
    return modules, {name: {m for m, _ in _imports(name, path, modules)
                            if m in modules and m != name}
                     for name, path in modules.items()}


def _cycles(graph):
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_import_graph_has_no_cycle():
    _, graph = _graph()
    assert _cycles(graph) == []


def test_the_cycle_check_sees_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == [["a", "b", "c"]]


def test_no_module_imports_another_modules_private_name():
    modules, _ = _graph()
    private = [(name, module, imported) for name, path in modules.items()
               for module, imported in _imports(name, path, modules)
               if imported and imported.startswith("_") and not imported.startswith("__")]
    assert private == []


def test_the_systems_and_control_import_no_experiment_package():
    """systems/ and control/ sit below the experiment stacks."""
    modules, graph = _graph()
    upward = [(name, target) for name in graph if name.startswith(
        ("impact_drake.systems", "impact_drake.control", "impact_drake.impact"))
        for target in graph[name] if target.startswith(
            ("impact_drake.dual_arm", "impact_drake.sweep", "impact_drake.faults",
             "impact_drake.feasible_speed", "impact_drake.commands"))]
    assert upward == []


def test_no_test_module_imports_another():
    """Shared test helpers live in conftest.py."""
    tests = REPO_ROOT / "tests"
    names = {path.stem for path in tests.glob("test_*.py")}
    found = [(path.name, node.module) for path in tests.glob("test_*.py")
             for node in ast.walk(ast.parse(path.read_text()))
             if isinstance(node, ast.ImportFrom) and node.module in names]
    assert found == []


def _package(module: str) -> str:
    """impact_drake.X for a module of subpackage X, else the module itself."""
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) > 2 else module


def _package_graph():
    modules, graph = _graph()
    packages = {_package(m) for m in modules}
    return {p: {_package(d) for m, deps in graph.items() if _package(m) == p for d in deps}
            - {p} for p in packages}


def test_the_package_graph_has_no_cycle():
    """Counting every import, function-local ones too, as packages."""
    assert _cycles(_package_graph()) == []


KINDS = ("impact_drake.single_arm", "impact_drake.dual_arm", "impact_drake.humanoid")
STUDIES = ("impact_drake.feasible_speed", "impact_drake.sweep", "impact_drake.faults",
           "impact_drake.calibration",
           "impact_drake.batch")


def test_the_kinds_import_neither_each_other_nor_the_studies():
    graph = _package_graph()
    for kind in KINDS:
        forbidden = (set(KINDS) | set(STUDIES)) - {kind}
        assert graph[kind] & forbidden == set(), kind


#: The function-local imports there may be, each saying why it is not at
#: module level in a `# deferred: <reason>` comment (on the import or on the
#: line above its block of imports): the CLI's start-up (its parser imports
#: every command module), numba's compile, an optional dependency (scipy), a
#: process that only loads scenarios. A new one raises this number on purpose.
MAX_DEFERRED_IMPORTS = 65


def _function_local_imports():
    """(path:line, says why) of every import inside a function of the package."""
    return [(f"{path.relative_to(REPO_ROOT)}:{line}", says_why)
            for path in sorted(PACKAGE.rglob("*.py"))
            for line, says_why in _local_imports_in(path.read_text())]


def _local_imports_in(source: str):
    """(line, says why) of every import inside a function of `source`; an
    import says why with `# deferred:` in a comment on its lines or on the
    line above the run of consecutive imports it belongs to."""
    lines = source.splitlines()
    for function in ast.walk(ast.parse(source)):
        if not isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for body in _statement_lists(function):
            first = None
            for statement in body:
                if not isinstance(statement, (ast.Import, ast.ImportFrom)):
                    first = None
                    continue
                first = first or statement
                comments = lines[statement.lineno - 1:statement.end_lineno] + [
                    lines[first.lineno - 2]]
                yield statement.lineno, any("# deferred:" in line for line in comments)


def _statement_lists(function):
    """The statement lists directly in `function` and in its if/try/with/for
    blocks, not in nested functions (which ast.walk visits on their own)."""
    pending = [function.body]
    while pending:
        body = pending.pop()
        yield body
        for statement in body:
            if isinstance(statement, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                continue
            for field in ("body", "orelse", "finalbody", "handlers"):
                child = getattr(statement, field, None)
                if isinstance(child, list) and child and isinstance(child[0], ast.AST):
                    pending.extend([child] if field != "handlers" else
                                   [handler.body for handler in child])


def test_every_function_local_import_says_why_it_is_deferred():
    imports = _function_local_imports()
    unexplained = [where for where, says_why in imports if not says_why]
    assert not unexplained, ("function-local imports without a '# deferred:' reason:\n"
                             + "\n".join(unexplained))
    assert len(imports) <= MAX_DEFERRED_IMPORTS, f"{len(imports)} function-local imports"


def test_the_deferred_import_check_sees_an_unexplained_import():
    source = ("import sys\n\n"
              "def f():\n    import os\n\n"
              "def g():\n    # deferred: numba\n    import numba\n    import numpy\n"
              "    x = 1\n    import json\n\n"
              "def h():\n    if True:\n        import csv  # deferred: a reason\n"
              "    def inner():\n        import re\n")
    assert sorted(_local_imports_in(source)) == [
        (4, False), (8, True), (9, True), (11, False), (15, True), (17, False)]
