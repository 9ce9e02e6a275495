"""Dependencies run one way (docs/layout.md): the engine knows nothing of
the analysis, the figures or Snakemake; the analysis knows nothing of numba,
the engine or the figures; the figures nothing of the engine or numba; the
workflow imports only what is cheap to import while Snakemake builds the DAG;
and no module of the project imports itself through others.

Read from the source with ``ast``, every import counted (also those inside
functions: a lazy import is still a dependency), so nothing is imported here.
The checker is tested on a small made-up tree first, so that a rule that can
never fail is caught."""
import ast
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def project_packages(root):
    """The top-level packages of the project: folders of ``root`` with an
    ``__init__.py`` (not the tests)."""
    return sorted(p.name for p in root.iterdir()
                  if (p / "__init__.py").is_file() and p.name != "tests")


def module_files(root, packages):
    """Dotted module name -> file, for every module of ``packages``."""
    modules = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            modules[name] = path
    return modules


def imports_of(name, path, modules):
    """Every import of module ``name`` (file ``path``): a set of (imported
    name, line). Relative imports are resolved; ``from pkg import sub`` names
    the module ``pkg.sub`` where there is one."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {(alias.name, node.lineno) for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                found.add((sub if sub in modules else target, node.lineno))
    return found


def import_graph(root):
    """Module -> {(imported name, line)} for every module of the project."""
    modules = module_files(root, project_packages(root))
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


def violations(graph, importer, forbidden):
    """Imports by modules of package ``importer`` of anything in the
    top-level names ``forbidden``, as 'module:line imports name'."""
    return sorted(f"{module}:{line} imports {target}"
                  for module, found in graph.items() if module.split(".")[0] == importer
                  for target, line in found if target.split(".")[0] in forbidden)


def cycles(graph):
    """The import cycles among the project's modules: each strongly connected
    component of more than one module (or a module importing itself), as a
    sorted list of names (Tarjan's algorithm)."""
    edges = {m: {t for t, _ in found if t in graph and t != m} for m, found in graph.items()}
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges[v]):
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
                out.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return sorted(out)


# ---- the checker itself, on a made-up tree


def write_tree(root, files):
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))


def test_checker_finds_forbidden_imports_and_cycles(tmp_path):
    write_tree(tmp_path, {
        "low/__init__.py": "",
        "low/a.py": "from . import b\n",
        "low/b.py": "def f():\n    from .a import g\n",        # a <-> b, lazily
        "low/c.py": "import numpy\n",
        "high/__init__.py": "",
        "high/x.py": "from low.c import h\nimport numba\n",
        "high/y.py": "from .x import k\n",
        "tests/__init__.py": "import high\n",                   # not a package of the project
    })
    graph = import_graph(tmp_path)
    assert sorted(graph) == ["high", "high.x", "high.y", "low", "low.a", "low.b", "low.c"]
    assert violations(graph, "high", {"numba"}) == ["high.x:2 imports numba"]
    assert violations(graph, "high", {"low"}) == ["high.x:1 imports low.c"]
    assert violations(graph, "low", {"high", "numba"}) == []
    assert cycles(graph) == [["low.a", "low.b"]]


# ---- the project

GRAPH = import_graph(REPO)


def test_the_project_packages_are_found():
    assert {"engine", "analysis", "figures", "timeseries", "plan"} <= set(project_packages(REPO))
    assert "engine.system" in GRAPH and "figures.spec" in GRAPH


@pytest.mark.parametrize("importer, forbidden", [
    pytest.param("engine", {"analysis"}, id="engine-not-analysis"),
    pytest.param("engine", {"figures", "snakemake", "matplotlib"}, id="engine-not-figures"),
    pytest.param("analysis", {"numba", "engine", "figures", "snakemake"}, id="analysis"),
    pytest.param("figures", {"engine", "numba", "snakemake"}, id="figures"),
    # the neutral numpy-only statistics package that engine and analysis share
    pytest.param("timeseries", {"engine", "analysis", "figures", "numba", "snakemake"},
                 id="timeseries"),
    # the run plan: plain Python, imported while Snakemake builds the DAG
    pytest.param("plan", {"engine", "analysis", "numba", "snakemake", "matplotlib",
                          "numpy", "scipy", "xarray"}, id="plan"),
])
def test_dependencies_run_one_way(importer, forbidden):
    assert violations(GRAPH, importer, forbidden) == []


def test_the_plan_reads_of_the_figures_only_their_design_facts():
    """plan/ may import figures.spec (plain Python: the design facts that the
    figures read too, one home for each), nothing else of figures/."""
    found = violations(GRAPH, "plan", {"figures"})
    assert [v for v in found if not v.endswith(" imports figures.spec")] == []
    assert found, "plan.runs reads figures.spec (else this test checks nothing)"


@pytest.mark.parametrize("packages", [
    pytest.param({"engine"}, id="engine"),
    pytest.param(None, id="across-packages-and-elsewhere"),
])
def test_no_import_cycles(packages):
    """No module imports itself through others: within the engine, and
    anywhere else."""
    found = cycles(GRAPH)
    if packages is None:
        found = [c for c in found if not {m.split(".")[0] for m in c} <= {"engine"}]
    else:
        found = [c for c in found if {m.split(".")[0] for m in c} <= packages]
    assert found == []


def smk_imports(text):
    """Top-level names imported by a Snakefile or rule file (``import X``,
    ``from X import``)."""
    return {m.group(1).split(".")[0] if m.group(1) else m.group(2)
            for m in re.finditer(r"^\s*(?:from\s+([\w.]+)\s+import|import\s+([\w.]+))",
                                 text, re.M)}


def test_workflow_imports_only_cheap_project_modules():
    """The workflow imports, of the project, only analysis.cost,
    analysis.accuracy, figures.spec and the run plan (the engine's code digest
    reads engine/sources.py from its file); importing those loads neither
    numba, matplotlib nor the engine."""
    files = [REPO / "Snakefile"] + sorted((REPO / "workflow" / "rules").glob("*.smk"))
    project = set(project_packages(REPO))
    used = {}
    for path in files:
        text = path.read_text()
        for name in smk_imports(text) & project:
            used.setdefault(name, []).append(path.name)
        for m in re.finditer(r"^\s*from\s+([\w.]+)\s+import\s+([\w, ]+?)(?:\s+as\s+\w+)?\s*(?:#.*)?$",
                             text, re.M):
            if m.group(1).split(".")[0] in project:
                used.setdefault(f"{m.group(1)}.{m.group(2).strip()}", []).append(path.name)
    cheap = {"analysis.cost", "analysis.accuracy", "figures.spec", "plan.naming", "plan.runs",
             "plan.scale", "plan.strains", "plan.schedule"}
    assert {k for k in used if "." in k} == cheap, used
    assert set(used) <= {"analysis", "figures", "plan"} | cheap, used
    probe = ("import sys, analysis.cost, analysis.accuracy, figures.spec, plan.naming, "
             "plan.runs, plan.scale, plan.strains, plan.schedule; "
             "print(sorted({m.split('.')[0] for m in "
             "sys.modules} & {'numba', 'matplotlib', 'engine', 'scipy'}))")
    out = subprocess.run([sys.executable, "-c", probe], cwd=REPO, capture_output=True,
                         text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout
