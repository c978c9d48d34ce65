"""The package's layout rules, read from its source: relative imports inside it, no sys.path edit,
nothing from tests/, no private name taken from another module; and every module imports once,
under its package name, without LAMMPS or MPI."""
import ast
import subprocess
import sys

from conftest import ROOT

PKG = ROOT / "pericrack"
SOURCES = sorted(PKG.rglob("*.py"))


def test_the_package_is_the_folder_at_the_top():
    assert (PKG / "__init__.py").exists() and (PKG / "__main__.py").exists()
    assert {p.parent.name for p in SOURCES} >= {"pericrack", "run", "cases", "analysis", "studies", "output"}
    # tools/ keeps the shell scripts only
    assert sorted(p.name for p in (ROOT / "tools").iterdir() if p.name != "__pycache__") == [
        "bootstrap-lammps.sh", "build.sh", "run-main.sh", "run-tests.sh", "sanitize.sh"]


def test_imports_are_relative_and_take_no_private_name():
    problems = []
    for path in SOURCES:
        tree = ast.parse(path.read_text(), str(path))
        where = path.relative_to(ROOT)
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and node.attr == "path" and getattr(node.value, "id", "") == "sys":
                problems.append(f"{where}:{node.lineno}: sys.path")
            if isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.split(".")[0] in ("pericrack", "tests", "conftest") or a.name.startswith("test_"):
                        problems.append(f"{where}:{node.lineno}: import {a.name}")
            if isinstance(node, ast.ImportFrom):
                mod = node.module or ""
                if node.level == 0 and (mod.split(".")[0] in ("pericrack", "tests", "conftest") or mod.startswith("test_")):
                    problems.append(f"{where}:{node.lineno}: from {mod} import (absolute, or from the tests)")
                if node.level > 0:
                    problems += [f"{where}:{node.lineno}: from {'.' * node.level}{mod} import {a.name} (private)"
                                 for a in node.names if a.name.startswith("_")]
    assert problems == []


def test_every_module_imports_once_without_lammps():
    code = ("import importlib, pkgutil, sys\n"
            "class Block:\n"
            "    def find_spec(self, name, path=None, target=None):\n"
            "        if name.split('.')[0] in ('lammps', 'mpi4py'):\n"
            "            raise ImportError('blocked: ' + name)\n"
            "sys.meta_path.insert(0, Block())\n"
            "before = list(sys.path)\n"
            "import pericrack\n"
            "names = [m.name for m in pkgutil.walk_packages(pericrack.__path__, 'pericrack.')]\n"
            "for n in names:\n"
            "    importlib.import_module(n)\n"
            "print(len(names), sys.path == before,\n"
            "      sorted(k for k in sys.modules if k.split('.')[0] in ('sweep', 'kw_cases', 'kw_worker', 'crack_metrics',\n"
            "                                                          'crack_speed', 'render_3d', 'tools')))\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    n, same_path, bare = p.stdout.split(maxsplit=2)
    assert int(n) == len([s for s in SOURCES if s.name != "__main__.py"]) and same_path == "True" and bare.strip() == "[]"
