"""The runtime boundary: what the FMUs run (``physics/`` and ``fmi/``) imports the standard
library only (and pythonfmu, which every pythonfmu FMU bundles); ``physics/`` imports nothing
else of the package."""

import ast
import subprocess
import sys
import textwrap
from pathlib import Path

import lorentz_fmu

PACKAGE = Path(lorentz_fmu.__file__).resolve().parent
HOST_LIBRARIES = ("numpy", "scipy", "fmpy", "matplotlib", "lxml", "plotly", "libcosimpy")


def test_the_fmu_runtime_imports_with_host_libraries_blocked():
    code = f"""
        import importlib, importlib.abc, pkgutil, sys

        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in {HOST_LIBRARIES!r}:
                    raise ImportError(f"host library {{name}} imported by the FMU runtime")

        sys.meta_path.insert(0, Block())
        import lorentz_fmu.physics, lorentz_fmu.fmi
        names = []
        for pkg in (lorentz_fmu.physics, lorentz_fmu.fmi):
            for m in pkgutil.iter_modules(pkg.__path__):
                importlib.import_module(f"{{pkg.__name__}}.{{m.name}}")
                names.append(m.name)
        print(" ".join(sorted(names)))
    """
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    expected = {"torque_unit", "orbit", "lorentz_torque", "rigid_body_attitude", "guard"}
    assert expected <= set(proc.stdout.split())


def _relative_imports(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text())
    return [(n.level, n.module or "") for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level]


def test_physics_imports_nothing_above_it():
    for path in (PACKAGE / "physics").glob("*.py"):
        for level, module in _relative_imports(path):
            assert level == 1, f"{path.name} imports {'.' * level}{module}: physics must not reach up"


def test_fmi_imports_only_physics_and_itself():
    for path in (PACKAGE / "fmi").glob("*.py"):
        for level, module in _relative_imports(path):
            assert level == 1 or module.startswith("physics"), f"{path.name} imports {'.' * level}{module}"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _import_graph() -> dict[str, set[str]]:
    """Every import between the package's modules, function-level ones included."""
    modules = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        tree = ast.parse(path.read_text())
        typing_only = {  # imports under `if TYPE_CHECKING:` are for annotations, never run
            id(n)
            for block in ast.walk(tree)
            if isinstance(block, ast.If) and getattr(block.test, "id", "") == "TYPE_CHECKING"
            for n in ast.walk(block)
        }
        for node in ast.walk(tree):
            if id(node) in typing_only:
                continue
            if isinstance(node, ast.ImportFrom) and node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                target = f"{base}.{node.module}" if node.module else base
                candidates = [target] + [f"{target}.{a.name}" for a in node.names]
            elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("lorentz_fmu"):
                candidates = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                candidates = [a.name for a in node.names if a.name.startswith("lorentz_fmu")]
            else:
                continue
            graph[name] |= {c for c in candidates if c in modules and c != name}
    return graph


def test_the_package_has_no_import_cycle():
    graph = _import_graph()
    # a module importing its own package's __init__ is not a cycle of layers
    graph = {m: {t for t in ts if not m.startswith(t + ".")} for m, ts in graph.items()}
    state: dict[str, int] = {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for t in sorted(graph[m]):
            if state.get(t) == 1:
                raise AssertionError("import cycle: " + " -> ".join([*path[path.index(t) :], t]))
            if t not in state:
                visit(t, [*path, t])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
