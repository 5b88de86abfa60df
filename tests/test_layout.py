"""The package's layers import only downwards, and every pipeline stage depends on the code
it runs and declares every report it writes (so `dvc status` cannot be clean while a
result is stale)."""

from __future__ import annotations

import ast
import json
import re
import subprocess
from functools import cache
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "traversa"

# The intended order (docs/DESIGN's layer table, the paper's: world, perception, learning,
# control, experiments, reporting, cli), lowest first: a module may import its own layer
# and the layers before it, never after. Stated, not fitted to the code: an import
# against it fails test_layers_import_only_downwards.
LAYERS = (
    (
        "config",
        "config_rules",
        "study_params",
        "blas",
        "errors",
        "engine",
        "palette",
        "fingerprints",
    ),
    ("world",),
    ("perception",),
    ("storage",),
    ("learning",),
    ("control",),
    ("experiments",),
    ("envs",),
    ("reporting",),
    ("cli",),
)
RANK = {name: rank for rank, names in enumerate(LAYERS) for name in names}


def module_file(module: str) -> Path | None:
    """The file of ``traversa.a.b``, or None when it is not a traversa module."""
    parts = module.split(".")
    if parts[0] != "traversa":
        return None
    base = PACKAGE.joinpath(*parts[1:])
    if base.with_suffix(".py").exists():
        return base.with_suffix(".py")
    if (base / "__init__.py").exists():
        return base / "__init__.py"
    return None


def imported_files(tree: ast.AST) -> set[Path]:
    """Every traversa module a syntax tree imports, at any depth (function-level too)."""
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        else:
            continue
        for name in names:
            path = module_file(name)
            if path is not None and path.name != "__init__.py":
                found.add(path)
    return found


@cache
def file_imports(path: Path) -> frozenset[Path]:
    return frozenset(imported_files(ast.parse(path.read_text())))


def packages_of(path: Path) -> list[Path]:
    """The package ``__init__`` files Python runs before it runs ``path``."""
    inits, folder = [], path.parent
    while folder.is_relative_to(PACKAGE):
        inits.append(folder / "__init__.py")
        folder = folder.parent
    return inits


def closure(files) -> set[Path]:
    """The files ``files`` import, transitively, with the package ``__init__`` files an
    import runs first (they re-export a few names: what they import is followed too)."""
    todo, seen = list(files), set()
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        if path.is_relative_to(PACKAGE):
            todo.extend(packages_of(path))
        if path != PACKAGE / "cli.py":  # its commands' imports are followed one by one
            todo.extend(file_imports(path))
    return seen


def layer(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def package_modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def test_every_module_sits_in_a_known_layer():
    unknown = [str(p.relative_to(ROOT)) for p in package_modules() if layer(p) not in RANK]
    unknown = [u for u in unknown if u != "traversa/__init__.py"]
    assert not unknown, f"modules outside the layers {sorted(RANK)}: {unknown}"


#: traversa/envs/__init__.py registers the Gymnasium environments on import (Gymnasium's
#: convention: ``import traversa.envs`` is all ``gymnasium.make`` needs).
INIT_IMPORTS = {PACKAGE / "envs" / "__init__.py": "from traversa.envs import registration"}


def test_package_init_files_hold_only_docstrings_and_re_exports():
    """A package's ``__init__`` holds its docstring, re-exports of its own modules' names
    (``from traversa.<package>.<module> import ...``) and their ``__all__``: no code of its
    own, and the stages list it (the closure follows what it imports)."""
    for path in PACKAGE.rglob("__init__.py"):
        package = ".".join(("traversa", *path.parent.relative_to(PACKAGE).parts))
        code = []
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
                continue
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(package + "."):
                continue
            if path in INIT_IMPORTS and ast.unparse(node).startswith(INIT_IMPORTS[path]):
                continue
            if isinstance(node, ast.Assign) and [ast.unparse(t) for t in node.targets] == [
                "__all__"
            ]:
                continue
            code.append(ast.unparse(node))
        assert not code, f"{path.relative_to(ROOT)} holds code: {code}"


def test_a_stage_depends_on_the_package_init_files_it_runs():
    files = closure({PACKAGE / "learning" / "training.py"})
    assert {PACKAGE / "__init__.py", PACKAGE / "learning" / "__init__.py"} <= files


def test_layers_import_only_downwards():
    upward = []
    for path in package_modules():
        if path == PACKAGE / "__init__.py":
            continue
        for target in file_imports(path):
            if RANK[layer(target)] > RANK[layer(path)]:
                upward.append(f"{path.relative_to(ROOT)} -> {target.relative_to(ROOT)}")
    assert not upward, "imports against the layers' direction:\n" + "\n".join(upward)


def import_circles(graph: dict[Path, set[Path]]) -> list[list[Path]]:
    """The strongly connected groups of more than one file (or a file importing itself)
    of an import graph (Tarjan's algorithm, iterative)."""
    index, low, on_stack, stack, circles, counter = {}, {}, set(), [], [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph.get(root, ()))))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter[0]
                    counter[0] += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                group = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    group.append(member)
                    if member == node:
                        break
                if len(group) > 1 or node in graph.get(node, ()):
                    circles.append(sorted(group))
    return circles


def test_no_import_circles():
    """No two modules import each other, directly or round a loop, lazy imports included."""
    graph = {p: set(file_imports(p)) for p in package_modules()}
    circles = [" <-> ".join(str(p.relative_to(ROOT)) for p in c) for c in import_circles(graph)]
    assert not circles, "import circles:\n" + "\n".join(circles)


def test_the_circle_test_sees_a_circle():
    a, b, c = Path("a.py"), Path("b.py"), Path("c.py")
    assert import_circles({a: {b}, b: {c}, c: {a}}) == [[a, b, c]]
    assert import_circles({a: {b}, b: set(), c: {c}}) == [[c]]
    assert import_circles({a: {b}, b: {c}, c: set()}) == []


def test_the_layer_test_sees_a_violation(tmp_path):
    """The checker itself: a world module importing the controller is caught."""
    tree = ast.parse("def f():\n    from traversa.control.controller import Controller\n")
    (target,) = imported_files(tree)
    assert RANK[layer(target)] > RANK["world"]


# --- the pipeline's stages ---------------------------------------------------------------


@cache
def stages() -> dict:
    return yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]


def notebook_tree(path: Path) -> ast.AST:
    cells = json.loads(path.read_text())["cells"]
    code = "\n".join(
        "".join(c["source"]) for c in cells if c["cell_type"] == "code"
    )  # papermill's injected parameters are plain assignments
    return ast.parse(code)


def cli_functions() -> dict[str, ast.FunctionDef]:
    tree = ast.parse((PACKAGE / "cli.py").read_text())
    return {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}


def cli_entry_files(subcommand: str, section: str | None) -> set[Path]:
    """What ``traversa <subcommand> [--section S]`` imports: cli.py's module level, the
    command's function and the cli functions it calls; a ``_<sub>_<section>`` helper only
    for its own section."""
    functions = cli_functions()
    module_level = ast.parse((PACKAGE / "cli.py").read_text())
    module_level.body = [n for n in module_level.body if not isinstance(n, ast.FunctionDef)]
    found = imported_files(module_level) | {PACKAGE / "cli.py"}
    todo, seen = [f"_cmd_{subcommand.replace('-', '_')}"], set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        found |= imported_files(functions[name])
        for node in ast.walk(functions[name]):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                callee = node.func.id
                if callee not in functions:
                    continue
                prefix = f"_{subcommand}_"
                if callee.startswith(prefix) and callee != f"{prefix}{section}":
                    continue
                todo.append(callee)
    return found


def stage_entry_files(stage: dict) -> set[Path]:
    cmd = " ".join(stage["cmd"].split())
    if cmd.startswith("papermill"):
        notebook = ROOT / re.search(r"(notebooks/\S+\.ipynb)", cmd).group(1)
        return imported_files(notebook_tree(notebook))
    words = cmd.split()
    if words[:2] == ["python", "-m"]:
        return {module_file(words[2])}
    assert words[0] == "traversa", (
        f"a stage command neither papermill, python -m nor traversa: {cmd}"
    )
    section = words[words.index("--section") + 1] if "--section" in words else None
    return cli_entry_files(words[1], section)


def declared_code(stage: dict) -> set[Path]:
    deps = [ROOT / d for d in stage.get("deps", []) if str(d).startswith("traversa")]
    return {p for p in deps if p.suffix == ".py"}


@pytest.mark.parametrize("name", sorted(stages()))
def test_stage_depends_on_exactly_the_code_it_runs(name):
    stage = stages()[name]
    needed = {p for p in closure(stage_entry_files(stage)) if p.is_relative_to(PACKAGE)}
    declared = declared_code(stage)
    missing = sorted(str(p.relative_to(ROOT)) for p in needed - declared)
    extra = sorted(str(p.relative_to(ROOT)) for p in declared - needed)
    fix = "; `python -m tests.stage_deps` rewrites the deps"
    assert not missing, f"stage {name} runs code it does not depend on: {missing}{fix}"
    assert not extra, f"stage {name} depends on code it never imports: {extra}{fix}"


def test_the_closure_follows_function_level_imports():
    """The cli imports Bullet's modules inside functions; the closure must still see them."""
    files = closure(cli_entry_files("generate", None))
    assert PACKAGE / "world" / "sim.py" in files
    assert PACKAGE / "experiments" / "experience.py" not in files
    assert PACKAGE / "experiments" / "experience.py" in closure(
        cli_entry_files("generate", "experience")
    )


def declared_outputs() -> set[str]:
    outs = set()
    for stage in stages().values():
        for key in ("outs", "metrics", "plots"):
            for out in stage.get(key, []):
                outs.add(next(iter(out)) if isinstance(out, dict) else out)
    return outs


def test_every_committed_report_is_a_declared_output():
    """A file under reports/ that no stage declares is one `dvc status` cannot see go stale."""
    listed = subprocess.run(
        ["git", "ls-files", "reports"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    if not listed:
        pytest.skip("not a git checkout")
    outs = declared_outputs()
    undeclared = [
        f for f in listed if f not in outs and not any(f.startswith(o + "/") for o in outs)
    ]
    assert not undeclared, f"reports no stage declares: {undeclared}"


# --- what a change re-runs --------------------------------------------------------------

#: A module that grows past this holds two concerns (docs/DESIGN: keep modules under it).
MAX_MODULE_LINES = 650
#: The recording writer and the modules that draw recordings: a change to any of them
#: must re-run only the stages that write a recording.
RECORDING_MODULES = {
    PACKAGE / "storage" / name
    for name in ("recordings.py", "recording_views.py", "placement_views.py", "wander_views.py")
}
#: The figures' style and palette: a change re-runs only the stages that draw.
STYLE_MODULES = {PACKAGE / "reporting" / "style.py", PACKAGE / "palette.py"}


def stage_outputs(stage: dict) -> list[str]:
    return [
        next(iter(out)) if isinstance(out, dict) else out
        for key in ("outs", "metrics", "plots")
        for out in stage.get(key, [])
    ]


def test_no_module_is_over_650_lines():
    long = {
        str(p.relative_to(ROOT)): n
        for p in package_modules()
        if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES
    }
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"


#: Which code only which stages may list: a module group, and the output suffix a stage
#: must write to list any of it.
NARROW_DEPS = {"recordings": (RECORDING_MODULES, ".rrd"), "style": (STYLE_MODULES, ".png")}


@pytest.mark.parametrize("group", sorted(NARROW_DEPS))
@pytest.mark.parametrize("name", sorted(stages()))
def test_only_the_stages_that_record_or_draw_depend_on_the_recordings_or_style(name, group):
    """A change to the recordings' code re-runs only the stages that write a recording,
    a change to the figures' style only the stages that draw."""
    modules, suffix = NARROW_DEPS[group]
    stage = stages()[name]
    writes = any(out.endswith(suffix) for out in stage_outputs(stage))
    listed = sorted(str(p.relative_to(ROOT)) for p in declared_code(stage) & modules)
    assert writes or not listed, f"stage {name} writes no {suffix} but depends on {listed}"


def test_readme_depends_on_at_most_12_files():
    code = declared_code(stages()["readme"])
    assert len(code) <= 12, sorted(str(p.relative_to(ROOT)) for p in code)
