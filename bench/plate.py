"""The benchmarks' common pieces: the full Kalthoff-Winkler plate deck and running lmp on it."""
import math
import os
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
PLUGIN = os.environ.get("PERICRACK_PLUGIN", str(ROOT / "build" / "pericrackplugin.so"))


def lps_coeff(e, delta, nu=0.3):
    """pair_coeff values of peri/lps for the steel at Poisson's ratio nu: K, G, delta, s0 = 0.01,
    alpha 0 (no bond breaks in the benchmarks' steps, so the critical stretch is PMB's; the deck's
    steel keeps G0 instead: potentials/maraging_steel_lps.in)."""
    return f"{e / (3 * (1 - 2 * nu)):.10e} {e / (2 * (1 + nu)):.10e} {delta:.10e} 0.01 0.0"


def plugins_of(ap, specs):
    """The plugins named by --plugin LABEL=PATH (repeated to compare builds in one run), in
    order; without any, the one plugin $PERICRACK_PLUGIN or build/'s, labelled ''."""
    plugins = {}
    for spec in specs or [f"={PLUGIN}"]:
        label, sep, path = spec.partition("=")
        if not sep or not pathlib.Path(path).is_file():
            ap.error(f"--plugin {spec}: expected LABEL=PATH of an existing plugin")
        plugins[label] = str(pathlib.Path(path).resolve())
    return plugins


def plate_deck(pair="peri/pmb", nx=201, ny=101, nz=9, dx=0.001, plugin=PLUGIN):
    """Commands for an nx x ny x nz maraging-steel plate (points on lattice integers), PMB or
    (pair peri/lps...) LPS at nu = 0.3, the plugin loaded; the caller appends fixes and the run."""
    e, rho = 191e9, 8000.0
    delta = 3.015 * dx
    c = 12 * e / (math.pi * delta ** 4)
    coeff = lps_coeff(e, delta) if pair.startswith("peri/lps") else f"{c:.10e} {delta:.10e} 0.01 0.0"
    return f"""plugin load {plugin}
units si
boundary s s s
atom_style peri
atom_modify map array
lattice sc {dx}
region box block -0.5 {nx - 0.5} -0.5 {ny - 0.5} -0.5 {nz - 0.5} units lattice
create_box 1 box
create_atoms 1 box
set group all density {rho}
set group all volume {dx ** 3}
pair_style {pair}
pair_coeff * * {coeff}
neighbor 0.0001 bin
"""


def run_lmp(script, nprocs=1, env=None):
    """Run lmp on the script in a scratch folder with nprocs MPI ranks; return (log, stdout)."""
    with tempfile.TemporaryDirectory() as wd:
        (pathlib.Path(wd) / "in.lmp").write_text(script)
        cmd = ["lmp", "-in", "in.lmp", "-log", "log", "-nocite"]
        if nprocs > 1:
            cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(nprocs), *cmd]
        proc = subprocess.run(cmd, cwd=wd, capture_output=True, text=True,
                              env=dict(os.environ, OMP_NUM_THREADS="1", **(env or {})))
        log_path = pathlib.Path(wd) / "log"
        log = log_path.read_text() if log_path.exists() else ""
    if proc.returncode != 0:
        sys.exit(f"lmp failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    return log, proc.stdout
