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
