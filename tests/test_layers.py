"""The packages' layers: every import of art_core and the plugin (``mitsuba_art``) --
module level or inside a function, absolute or relative -- goes down the declared
order below or stays in its layer, and no imports form a cycle."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"art_core": ROOT / "art_core", "mitsuba_art": ROOT / "plugin"}

#: Bottom first.  A module may import its own layer's modules (without a cycle) and
#: those of the layers below it, never one above.
LAYERS = [
    # digit arithmetic, IDs, the argument check
    ["art_core._llvm", "art_core._version", "art_core.validate", "art_core.scramble", "art_core.ids",
     "art_core.snap"],
    # the runtime: tables, their device copies, lattices, the nets' flips as data
    ["art_core.table"],
    ["art_core.device"],
    ["art_core.lattice", "art_core.flips"],
    # Algorithm 2, projections, windows, the uniform level; then what the sampler delivers
    ["art_core.sequence"],
    ["art_core.samples", "art_core.screen"],
    ["art_core.screen_keys"],
    # measurement of point sets
    ["art_core.analysis"],
    # construction
    ["art_core.optimize", "art_core.rank", "art_core.nets"],
    ["art_core.build"],
    # adaptive sampling
    ["art_core.density"],
    ["art_core.adaptive_setup"],
    ["art_core.adaptive_drjit"],
    ["art_core.adaptive"],
    ["art_core.plots"],
    ["art_core"],
    # the plugin: its parameters below its samplers
    ["mitsuba_art.ld"],
    ["mitsuba_art.zsobol"],
    ["mitsuba_art.reference"],
    ["mitsuba_art.config", "mitsuba_art.parameters"],
    # the constructions, each in its module, below the samplers that dispatch to them
    ["mitsuba_art.common"],
    ["mitsuba_art.screen_order", "mitsuba_art.emitters", "mitsuba_art.screen_keys"],
    ["mitsuba_art.nets", "mitsuba_art.jittered", "mitsuba_art.windows"],
    ["mitsuba_art.pixel"],
    ["mitsuba_art.sobol_keys"],
    ["mitsuba_art.sampler"],
    ["mitsuba_art"],
    ["mitsuba_art.capture"],
]
#: Names of the checkout's other code that neither package may import.
FORBIDDEN = ("scripts", "tests", "study", "exr", "softshadow", "conftest", "helpers")


def modules(packages=PACKAGES):
    """Module name -> source file, for every ``.py`` file of ``packages``."""
    out = {}
    for pkg, folder in packages.items():
        for f in sorted(folder.glob("*.py")):
            out[pkg if f.stem == "__init__" else f"{pkg}.{f.stem}"] = f
    return out


def imported(name: str, source: str, known) -> set:
    """The names that ``source`` (module ``name``) imports anywhere -- module level, in
    functions and classes -- resolved to absolute names; ``from P import x`` names the
    module ``P.x`` where that is one of ``known``, else ``P``."""
    package = name if known[name].name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                parts = parts[:len(parts) - node.level + 1]
                base = ".".join(parts + ([base] if base else []))
            for a in node.names:
                out.add(f"{base}.{a.name}" if f"{base}.{a.name}" in known else base)
    return out


def graph(packages=PACKAGES):
    """``(edges, external)``: module -> the modules of ``packages`` it imports, and
    module -> every absolute name it imports."""
    known = modules(packages)
    edges, names = {}, {}
    for m, f in known.items():
        names[m] = imported(m, f.read_text(), known)
        edges[m] = set()
        for t in names[m]:
            while t not in known and "." in t:           # art_core.x.y -> art_core.x
                t = t.rpartition(".")[0]
            if t in known and t != m:
                edges[m].add(t)
    return edges, names


def cycles(edges) -> list:
    """The strongly connected components of more than one module (Tarjan), each as one
    cycle through it."""
    index, low, stack, on, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(_cycle_in(edges, comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def _cycle_in(edges, comp):
    """One cycle inside the strongly connected ``comp``: a path back to its first module."""
    start = min(comp)
    path, seen = [start], {start}
    while True:
        nxt = sorted(w for w in edges[path[-1]] if w in comp)
        if start in nxt:
            return path + [start]
        w = next((w for w in nxt if w not in seen), None)
        if w is None:             # dead end inside the component: back up
            path.pop()
            if not path:
                return sorted(comp)
            continue
        path.append(w)
        seen.add(w)


def upward(edges, layers=LAYERS) -> list:
    """The imports that go up the layer order: ``(importer, layer, imported, layer)``."""
    level = {m: i for i, layer in enumerate(layers) for m in layer}
    return [(m, level[m], t, level[t]) for m in sorted(edges) for t in sorted(edges[m]) if level[t] > level[m]]


def test_every_module_has_a_layer():
    edges, _ = graph()
    placed = {m for layer in LAYERS for m in layer}
    assert sorted(set(edges) - placed) == [], "place each new module in LAYERS (tests/test_layers.py)"
    assert sorted(placed - set(edges)) == [], "LAYERS names modules that do not exist"


def test_no_import_cycle():
    edges, _ = graph()
    assert cycles(edges) == []


def test_imports_go_down_the_layers():
    edges, _ = graph()
    assert upward(edges) == []


def test_art_core_never_imports_the_plugin_or_the_checkout():
    _, names = graph()
    for m, imports in names.items():
        tops = {n.split(".")[0] for n in imports}
        assert not tops & set(FORBIDDEN), (m, sorted(tops & set(FORBIDDEN)))
        if m.split(".")[0] == "art_core":
            assert "mitsuba_art" not in tops and "plugin" not in tops, m


def test_a_planted_cycle_and_upward_import_are_found(tmp_path):
    """The checks on a package whose bottom module imports (inside a function) the top one."""
    pkg = tmp_path / "toy"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("from .top import f\n")
    (pkg / "low.py").write_text("def g():\n    from . import top\n    return top\n")
    (pkg / "top.py").write_text("from toy.low import g\n\ndef f():\n    return g()\n")
    edges, _ = graph({"toy": pkg})
    assert edges == {"toy": {"toy.top"}, "toy.low": {"toy.top"}, "toy.top": {"toy.low"}}
    assert cycles(edges) == [["toy.low", "toy.top", "toy.low"]]
    assert upward(edges, [["toy.low"], ["toy.top"], ["toy"]]) == [("toy.low", 0, "toy.top", 1)]


def test_function_level_imports_are_counted():
    """The package registers its samplers with ``from .sampler import make_classes`` inside
    ``register``, and ``capture`` imports the package inside its functions: both are edges."""
    edges, _ = graph()
    assert "mitsuba_art.sampler" in edges["mitsuba_art"] and "mitsuba_art" in edges["mitsuba_art.capture"]


def test_derived_table_data_has_one_cache():
    """Every module asks ``art_core.table.derived`` for what it derives from a table: no
    other module keeps a weak-keyed cache of tables (the adaptive sampler's, keyed by its
    densities, is not a table's)."""
    for name, path in modules().items():
        if name in ("art_core.table", "art_core.adaptive_drjit"):
            continue
        assert "WeakKeyDictionary" not in path.read_text(), name
