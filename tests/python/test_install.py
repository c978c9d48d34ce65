"""The installed ways: `cmake --install` puts the plugin (and the decks the package runs) under a
prefix, from which the newer hosts load it at start-up through LAMMPS_PLUGIN_PATH; the package
installs offline into a venv with Debian's setuptools and runs from outside the checkout."""
import os
import pathlib
import subprocess
import sys

import pytest

from conftest import PLUGIN, ROOT, host as host_facts

# the tools that are not under test (cmake, venv, pip) run without tools/sanitize.sh's LD_PRELOAD
NOT_UNDER_TEST = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
STYLES = [("pair", "peri/pmb/fast"), ("pair", "peri/lps/fast"), ("fix", "peri/precut"), ("fix", "peri/impactor"), ("fix", "peri/timestep"),
          ("fix", "peri/energy"), ("compute", "crack/tip")]


@pytest.fixture(scope="module")
def prefix(tmp_path_factory):
    """`cmake --install` of the build the tests run (the folder of PERICRACK_PLUGIN)."""
    build = PLUGIN.parent
    if not (build / "cmake_install.cmake").exists():
        pytest.skip(f"{PLUGIN} is not in a CMake build folder (no cmake_install.cmake)")
    p = tmp_path_factory.mktemp("prefix")
    r = subprocess.run(["cmake", "--install", str(build), "--prefix", str(p)], capture_output=True, text=True,
                       timeout=120, env=NOT_UNDER_TEST)
    assert r.returncode == 0, r.stdout + r.stderr
    return p


def installed_styles(prefix, script, plugin_path):
    """Which styles the host's lmp knows after script, in the environment of the prefix's env.sh
    (LAMMPS_PLUGIN_PATH only where plugin_path)."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    env.pop("LAMMPS_PLUGIN_PATH", None)
    out = subprocess.run(["bash", "-c", f". {prefix / 'share/pericrack/env.sh'}; "
                          + ("" if plugin_path else "unset LAMMPS_PLUGIN_PATH; ") + "lmp -nocite -log none"],
                         input=script + "".join(f"info styles {c}\n" for c in ("pair", "fix", "compute")),
                         capture_output=True, text=True, timeout=120, env=env)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    return {(c, n) for c, n in STYLES if f" {n} " in out.stdout.replace("\n", " ")}, out.stdout


def test_cmake_install_puts_the_plugin_and_the_decks_under_the_prefix(prefix):
    lib = prefix / "lib" / "pericrack"
    assert (lib / "pericrackplugin.so").read_bytes() == PLUGIN.read_bytes()
    assert (lib / "pericrackplugin.so.source").read_text() == pathlib.Path(str(PLUGIN) + ".source").read_text()
    share = prefix / "share" / "pericrack"
    for f in ("examples/kalthoff-winkler/kw.in", "potentials/maraging_steel.in"):
        assert (share / f).read_bytes() == (ROOT / f).read_bytes()
    env = (share / "env.sh").read_text()
    assert f'export PERICRACK_PLUGIN="{lib}/pericrackplugin.so"' in env
    assert f'export LAMMPS_PLUGIN_PATH="{lib}' in env and f'export PERICRACK_ROOT="{share}"' in env


def test_newer_hosts_load_the_installed_plugin_from_lammps_plugin_path(prefix):
    if not host_facts()["plugin_path_autoload"]:
        pytest.skip(f"{host_facts()['name']} reads no LAMMPS_PLUGIN_PATH: `plugin load` (the next test)")
    styles, out = installed_styles(prefix, "", plugin_path=True)
    assert styles == set(STYLES), out[-3000:]
    assert f"Loaded 1 plugins from {prefix / 'lib' / 'pericrack'}" in out
    # without the variable no style: the load above was the variable's
    assert installed_styles(prefix, "", plugin_path=False)[0] == set()


def test_every_host_loads_the_installed_plugin_by_plugin_load(prefix):
    styles, out = installed_styles(prefix, f"plugin load {prefix / 'lib/pericrack/pericrackplugin.so'}\n",
                                   plugin_path=False)
    assert styles == set(STYLES), out[-3000:]


def test_venv_install_offline_runs_outside_the_checkout(prefix, tmp_path):
    """The README's install: a venv that sees the system's packages (numpy, LAMMPS' module),
    pip with no index and no build isolation (Debian's setuptools builds it)."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True, timeout=120,
                   env=NOT_UNDER_TEST)
    r = subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "--no-build-isolation", "--no-index", str(ROOT)],
                       capture_output=True, text=True, timeout=300, env=NOT_UNDER_TEST)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PERICRACK_ROOT", "PERICRACK_PLUGIN")}
    away = tmp_path / "elsewhere"
    away.mkdir()
    code = ("import pericrack, pericrack.cases.kw as kw, pericrack.run.lammps as l\n"
            "print(pericrack.__file__); print(kw.DECK); print(l.PLUGIN)\n")
    # with the prefix's variables (env.sh): the decks and the plugin of the prefix
    share = prefix / "share" / "pericrack"
    out = subprocess.run([str(venv / "bin" / "python"), "-c", code], cwd=away, capture_output=True, text=True,
                         timeout=60, env=dict(env, PERICRACK_ROOT=str(share),
                                              PERICRACK_PLUGIN=str(prefix / "lib/pericrack/pericrackplugin.so")))
    assert out.returncode == 0, out.stderr
    where, deck, plugin = out.stdout.split()
    assert pathlib.Path(where).is_relative_to(venv) and not pathlib.Path(where).is_relative_to(ROOT)
    assert pathlib.Path(deck) == share / "examples/kalthoff-winkler/kw.in" and pathlib.Path(deck).exists()
    assert pathlib.Path(plugin).read_bytes() == PLUGIN.read_bytes()
    # the command line, as a module and as the installed script
    for cmd in ([str(venv / "bin" / "python"), "-m", "pericrack"], [str(venv / "bin" / "pericrack")]):
        h = subprocess.run(cmd + ["run", "--help"], cwd=away, capture_output=True, text=True, timeout=60, env=env)
        assert h.returncode == 0 and h.stdout.startswith("usage: python3 -m pericrack run"), h.stderr


def test_the_checkout_runs_without_pythonpath(tmp_path):
    """From a checkout's root `python3 -m pericrack` needs no PYTHONPATH, and from elsewhere it is
    not found (what finds it is the working directory, not an installed copy)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    here = subprocess.run([sys.executable, "-m", "pericrack", "list", "kw", "--dx", "0.004", "--results",
                           str(tmp_path)], cwd=ROOT, capture_output=True, text=True, timeout=120, env=env)
    assert here.returncode == 0 and here.stdout.split()[:3] == ["reference", "reference", "new"], here.stderr
    away = subprocess.run([sys.executable, "-m", "pericrack", "--help"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=60, env=env)
    assert away.returncode != 0 and "No module named pericrack" in away.stderr
