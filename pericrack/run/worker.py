"""Running Kalthoff-Winkler cases: the worker that drives LAMMPS through its Python module (one
case, all MPI ranks; it reads the crack tips and the impactor through the library interface every
sample, writes result.json, the damage map at 91.35 us and the tips series), the build a result
records (the plugin's sha256, the host LAMMPS version), and run_cases (pericrack.run.sweep's runner:
resume, one writer per folder, progress lines).

    /usr/bin/python3 -m pericrack.run.worker _worker PARAMS_JSON FOLDER    # what run_cases starts

The plugin is $PERICRACK_PLUGIN, else build/pericrackplugin.so of the checkout (PLUGIN)."""
import json
import os
import pathlib
import sys
import time

from . import sweep  # the runner: resume, one writer per folder, progress; shared with any deck
from .lammps import PLUGIN, child_env, lammps_version, python_command
from .sweep import die_with_parent, file_sha256, lock_folder, write_json
from ..analysis.files import tips_csv
from ..cases.kw import KWDIR, DECK, MAP_SAMPLE, SAMPLE_US, canonical, case_dir, case_params
from ..analysis.results import case_metrics

TIP_FIELDS = ["tx", "ty", "tz", "length", "path", "speed", "n", "tinit", "tedge"]


def plugin_sha256(path=None):
    """sha256 of the plugin file's bytes (any rebuild with other code changes it); None when
    there is no such file (LAMMPS then reports the failed load)."""
    path = pathlib.Path(path or PLUGIN)
    return file_sha256(path) if path.is_file() else None


def plugin_source_sha256(path=None):
    """The sha256 of the sources the plugin was linked from (its sidecar <plugin>.source, written
    by cmake/source_id.cmake after each link), or None where the plugin has none (a copy, an
    older build): then only its bytes identify it."""
    f = pathlib.Path(str(path or PLUGIN) + ".source")
    try:
        v = f.read_text().strip()
    except OSError:
        return None
    return v if len(v) == 64 and all(c in "0123456789abcdef" for c in v) else None


def build_id():
    """What a reused result must have been made with."""
    return {"plugin_sha256": plugin_sha256(), "plugin_source_sha256": plugin_source_sha256(),
            "lammps_version": lammps_version()}


def _lmp_vars(params, outdir):
    v = {"dx": params["dx"], "mc": params["mc"], "area": params["area"], "mult": params["mult"],
         "seed": params["seed"], "out": str(outdir), "kwdir": str(KWDIR), "norun": 1,
         "nsample": params["nsample"], "plugin": str(PLUGIN), "s0_rule": params["s0_rule"],
         "pair": params.get("pair", "peri/pmb"), **params.get("vars", {})}
    args = []
    for k, val in v.items():
        args += ["-var", k, str(val)]
    return args


def _peak_rss_mb():
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def worker(params, outdir):
    """Run one case in this process (all MPI ranks of COMM_WORLD); rank 0 writes the result.

    Every rank dies with its parent (the driver, or mpirun). Rank 0 holds the folder's lock; all
    files are written relative to the folder, the working directory of every rank."""
    global PLUGIN
    die_with_parent()
    PLUGIN = PLUGIN.resolve()    # before the worker moves into its folder
    import numpy as np
    comm = None
    try:
        from mpi4py import MPI
        comm = MPI.COMM_WORLD if MPI.COMM_WORLD.Get_size() > 1 else None
    except ImportError:
        pass
    rank = comm.Get_rank() if comm else 0
    nranks = comm.Get_size() if comm else 1
    folder = outdir
    os.chdir(folder)
    outdir = pathlib.Path(".")
    lock, refused = None, None
    if rank == 0:
        try:
            lock = lock_folder(outdir)
        except RuntimeError as e:
            refused = f"worker: {folder}: {e}: another worker writes into this folder; not started"
    if comm:
        refused = comm.bcast(refused, root=0)
    if refused:
        if rank == 0:
            print(refused, file=sys.stderr, flush=True)
        return {"status": "refused"}
    from lammps import lammps, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR
    t0 = time.time()
    build = {"plugin_sha256": plugin_sha256(), "plugin_source_sha256": plugin_source_sha256(),
             "lammps_version": None}    # the bytes it loads, and the sources they were linked from
    args = ["-log", "log.lammps", "-screen", "none", "-nocite"] + _lmp_vars(params, outdir)
    lmp = lammps(cmdargs=args, comm=comm) if comm else lammps(cmdargs=args)
    build["lammps_version"] = lmp.version()
    lmp.file(str(DECK))
    ne = int(lmp.extract_variable("ne"))
    natoms = int(lmp.get_natoms())
    dt = float(lmp.extract_variable("dtpd"))
    seeds = {}
    series = {"time": [], "imp_y": [], "imp_vy": [], "imp_fy": [], "contacts": [], "body_py": []}
    for s in "LR":
        for f in TIP_FIELDS:
            series[f"{s}_{f}"] = []
    mc_info = None

    def sample():
        series["time"].append(float(lmp.get_thermo("time")))
        for s in "LR":
            vec = lmp.extract_compute(f"tip{s}", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)
            for k, f in enumerate(TIP_FIELDS):
                series[f"{s}_{f}"].append(float(vec[k]))
        imp = [lmp.extract_fix("imp", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, k) for k in range(15)]
        series["imp_y"].append(imp[1])
        series["imp_vy"].append(imp[4])
        series["imp_fy"].append(imp[7])
        series["contacts"].append(imp[9])
        # the plate's momentum along y from its particles (mass rho V each), for the momentum
        # balance with the impactor (gather_atoms hands every rank all atoms, ordered by ID)
        vel = np.ctypeslib.as_array(lmp.gather_atoms("v", 1, 3)).reshape(-1, 3)
        series["body_py"].append(float(np.dot(pmass, vel[:, 1])))

    def progress(k):
        if rank == 0:
            tmp = outdir / "progress.json.tmp"
            tmp.write_text(json.dumps({"sample": k, "of": params["nsample"], "time_us": series["time"][-1] * 1e6,
                                       "L_mm": series["L_length"][-1] * 1e3, "R_mm": series["R_length"][-1] * 1e3,
                                       "wall_s": time.time() - t0}))
            os.replace(tmp, outdir / "progress.json")

    lmp.command("run 0 post no")     # set up: bonds, cuts, first sample at t = 0
    pmass = (np.ctypeslib.as_array(lmp.gather_atoms("rmass", 1, 1)) *
             np.ctypeslib.as_array(lmp.gather_atoms("vfrac", 1, 1))).copy()
    for s in "LR":
        vec = lmp.extract_compute(f"tip{s}", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)
        seeds[s] = [float(vec[0]), float(vec[1])]
    horizon = float(lmp.extract_variable("delta"))
    plate_x = [float(lmp.extract_variable("xlo_plate")), float(lmp.extract_variable("xhi_plate"))]
    notch = params.get("vars", {}).get("notch", "cut")
    notch_info = {"notch": notch}
    if notch == "cut":
        notch_info["bonds_cut"] = lmp.extract_fix("notch", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 0)
    sample()
    if params["mc"] != "none":
        mc_info = {"bonds_cut": lmp.extract_fix("mc", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 0),
                   "cracks": lmp.extract_fix("mc", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 1),
                   "cracks_cutting_nothing": lmp.extract_fix("mc", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 2)}
    progress(0)
    damage_map = None
    for k in range(1, params["nsample"] + 1):
        lmp.command(f"run {ne} pre no post no")
        sample()
        progress(k)
        if k == MAP_SAMPLE:
            x0 = lmp.gather_atoms("x0", 1, 3)
            dmg = lmp.gather("c_dmg", 1, 1)
            # run-only damage: precut's per-atom column 2, or damage/atom itself without micro-cracks
            # (gather takes a fix's whole per-atom array: "f_mc[2]" is an unknown fix ID to it and
            # came back as zeros with a warning)
            if params["mc"] == "none":
                run = np.ctypeslib.as_array(lmp.gather("c_dmg", 1, 1)).copy()
            else:
                run = np.ctypeslib.as_array(lmp.gather("f_mc", 1, 2)).reshape(-1, 2)[:, 1].copy()
            if rank == 0:
                damage_map = (np.ctypeslib.as_array(x0).reshape(-1, 3).copy(),
                              np.ctypeslib.as_array(dmg).copy(), run)
    wall = time.time() - t0
    rss = _peak_rss_mb()
    rss_all = comm.allgather(rss) if comm else [rss]
    lmp.close()
    if rank != 0:
        return None
    if damage_map is not None:
        np.savez_compressed(outdir / "damage_91.4us.npz", x0=damage_map[0], damage=damage_map[1],
                            run_damage=damage_map[2], time_us=MAP_SAMPLE * SAMPLE_US)
    result = {"status": "ok", "params": params, "natoms": natoms, "dt": dt, "steps_per_sample": ne,
              "nranks": nranks, "wall_s": wall, "peak_rss_mb_per_rank": max(rss_all),
              "peak_rss_mb_total": sum(rss_all), "seeds": seeds, "horizon": horizon, "plate_x": plate_x,
              "notch": notch_info, "microcracks": mc_info, "build": build, "series": series}
    result["metrics"] = case_metrics(result)
    tips_csv(outdir / "tips.txt", outdir / "tips.csv")
    write_json(outdir / "result.json", result)
    lock.close()
    return result


def state_of(results, name, params, build=None):
    """'done', 'failed', 'partial', 'new', 'mismatch' (other parameters), 'rebuilt' (another
    build) or 'running' of a case folder (pericrack.run.sweep state_of)."""
    return sweep.state_of(case_dir(results, name), params, build)


def _worker_cmd(np_, params, outdir):
    # the worker runs in outdir (its working directory); the path is passed for its messages
    return python_command(["-m", "pericrack.run.worker", "_worker", json.dumps(params), str(outdir)], np_)


def _watch(folder):
    """The progress line of a running worker (its progress.json), or None."""
    pj = pathlib.Path(folder) / "progress.json"
    if not pj.exists():
        return None
    pr = json.loads(pj.read_text())
    return (f"{pr['time_us']:6.1f} us ({pr['sample']}/{pr['of']}) L {pr['L_mm']:5.1f} mm R {pr['R_mm']:5.1f} mm  "
            f"{pr['wall_s']:6.0f} s")


def run_cases(names, dx=0.002, results=None, np_=1, jobs=None, nsample=27, s0_rule="energy",
              force=False, echo=print, poll=2.0, pair="peri/pmb", deck_vars=None, accept_build=False, build=None,
              deck=None, engine=None, canon=None):
    """Run the cases not finished yet; returns {canonical name: state} ('done', 'ran', 'failed').
    A finished result with other parameters, or of another build (plugin bytes, host LAMMPS
    version), raises RuntimeError unless force (moved aside and run again); accept_build keeps a
    result of another build as done; build: the function a reused result's build is compared
    with (default build_id), canon: applied to a result's recorded build first (a study's
    equivalences of builds); deck: the deck hash the results record (kw.case_params). A folder
    whose worker still runs raises RuntimeError. engine: where the cases run (pericrack.run.engines;
    default this machine; jobs then defaults to the cores // np_, on a dask cluster to its threads).
    The runner is pericrack.run.sweep's run_cases; each worker takes its folder's lock itself."""
    results = pathlib.Path(results or default_results(dx, pair)).expanduser().resolve()
    cases = case_list(names, dx, results, np_, nsample, s0_rule, pair, deck_vars, deck)
    echo(f"[driver] {len(cases)} case(s) in {results}, {np_} rank(s) each")
    return run_case_list(cases, np_, jobs, force, accept_build, build, echo, poll, engine, canon)


def case_list(names, dx, results, np_=1, nsample=27, s0_rule="energy", pair="peri/pmb", deck_vars=None, deck=None,
              prefix=""):
    """The pericrack.run.sweep Cases of the named Kalthoff-Winkler cases in the folder results
    (made; each case's key is prefix + its canonical name, so cases of several folders can run
    together)."""
    # absolute: each worker runs inside its case folder
    results = pathlib.Path(results).expanduser().resolve()
    results.mkdir(parents=True, exist_ok=True)
    env = child_env(PERICRACK_PLUGIN=PLUGIN.resolve())
    cases = []
    for n in dict.fromkeys(canonical(n) for n in names):
        p = case_params(n, dx, nsample, s0_rule, pair, deck_vars, deck)
        d = case_dir(results, n)
        cases.append(sweep.Case(prefix + n, d, p, _worker_cmd(np_, p, d), env=env, out="worker.out", lock=False,
                                watch=_watch))
    return cases


def layout(n_cases, np_=None, jobs=None, engine=None):
    """(MPI ranks per case, cases side by side) for a batch of n_cases. np_ given: it, with jobs
    (None: run_case_list's default, cores // np_). np_ None, the layout with more runs per hour:
    on this machine serial cases side by side, as many as its cores, when the batch holds at least
    that many, else one case on all the cores (at 1 mm two serial cases side by side make 1.18-1.19
    times the runs per hour of one case on 2 ranks after the other: bench/bench_throughput.py,
    docs/performance.md); on a cluster (engine dask:...) serial cases, its workers side by side."""
    if np_ is not None:
        return np_, jobs
    if engine not in (None, "local"):
        return 1, jobs
    cores = os.cpu_count() or 1
    return (1, jobs or cores) if n_cases >= cores else (cores, 1)


def run_case_list(cases, np_=1, jobs=None, force=False, accept_build=False, build=None, echo=print, poll=2.0,
                  engine=None, canon=None, canon_params=None):
    """run_cases for a list of case_list Cases (of one or more folders); canon, canon_params:
    applied to a finished result's recorded build and parameters before they are compared (a
    study's equivalences)."""
    local = engine in (None, "local")
    jobs = jobs or (max(1, (os.cpu_count() or 1) // max(1, np_)) if local else None)
    return sweep.run_cases(cases, jobs, force, accept_build, build or build_id, echo, poll, tag="[driver]",
                           rerun_hint="another --results folder", engine=engine, canon=canon,
                           canon_params=canon_params)


def default_results(dx, pair="peri/pmb"):
    """~/pericrack-results/kw-dx<mm>mm[-fast] (outside the checkout; $PERICRACK_RESULTS sets the root)."""
    suffix = "" if pair == "peri/pmb" else "-" + pair.split("/")[-1]
    return sweep.DEFAULT_ROOT / f"kw-dx{dx * 1e3:g}mm{suffix}"


def worker_main(argv):
    """`_worker PARAMS_JSON FOLDER`: run one case; exit status 0 done, 1 failed, 3 refused (the
    folder's lock is held by another worker)."""
    res = worker(json.loads(argv[1]), argv[2])
    if res is not None and res.get("status") == "refused":
        return 3
    return 0 if res is None or res.get("status") == "ok" else 1


if __name__ == "__main__":
    if len(sys.argv) != 4 or sys.argv[1] != "_worker":
        sys.exit("usage: python3 -m pericrack.run.worker _worker PARAMS_JSON FOLDER (started by run_cases)")
    sys.exit(worker_main(sys.argv[1:]))
