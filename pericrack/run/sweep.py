"""Run a LAMMPS input deck over a grid of `-var` values and seeds, each case in its own folder,
resumably; collect what the deck wrote (rows of `fix ave/time` files, thermo values of the log);
tabulate (CSV and markdown). docs/driver.md has a worked example.

    from pericrack.run import sweep
    s = sweep.DeckSweep("in.block", grid={"v": [1, 2], "n": [4, 5]}, seeds=[1, 2],
                        results="~/pericrack-results/block",
                        outputs={"natoms": sweep.thermo("Atoms"),
                                 "vy": sweep.ave_time("vcm.txt", "v_vy")})
    s.run()                                    # {case name: 'ran' | 'done' | 'failed'}
    csv_path, md_path = s.write_tables()

A case is one point of the cartesian product of the grid's value lists (in the order given, the
last name varying fastest) and one seed (passed as `-var seed K`, seed_var names it otherwise),
plus the `fixed` variables every case gets. Its folder is results/<name>, name = the grid values
and the seed (`n=4_v=1_seed=2`); LAMMPS runs there (`lmp -in DECK -var ...`, its working
directory: the deck's relative output paths land in the folder; `mpirun -np N` when np > 1).

Resume: a case folder with a finished `result.json` is not run again when its parameters (every
-var value and the sha256 of the deck and of the `inputs` files it reads) and its build (the
LAMMPS version line of `lmp -h`, the plugin's sha256 when `plugin` is given) are those asked
for now. Other parameters or another build stop the sweep with what differs (a finished result
is never silently reused nor overwritten) unless force (the old folder is moved aside to
<name>.old-<time>, never deleted; accept_build keeps a result of another build). A failed or
unfinished attempt is moved aside and run again. The folder's writer holds `worker.lock`
(fcntl.flock; a second writer refuses) and dies with the process that started it.

The same runner (`run_cases`, `Case`) runs the Kalthoff-Winkler cases of pericrack.cli.

Progress: one line per started and finished case with cases done / running / left, the elapsed
time and the estimated remaining time (the mean wall time of the cases finished in this call x
the cases left and running / the cases side by side, less the time the running ones have had)."""
import argparse
import ctypes
import fcntl
import hashlib
import itertools
import json
import math
import os
import pathlib
import re
import shutil
import signal
import sys
import time

from ..analysis.files import read_ave_time
from . import engines
from .lammps import lammps_version_line, mpi_prefix
from ..output.tables import markdown, write_csv
LOCK = "worker.lock"
RESULT = "result.json"
PR_SET_PDEATHSIG = 1
DEFAULT_ROOT = pathlib.Path(os.environ.get("PERICRACK_RESULTS", "~/pericrack-results")).expanduser()
_VAR_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


# ------------------------------------------------------------------------------ one writer --
def _set_pdeathsig(prctl, parent_pid):
    """Ask the kernel for SIGTERM when the parent dies; exit now if it died already."""
    if prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) != 0:
        os._exit(125)
    if os.getppid() != parent_pid:
        os._exit(125)


def _libc_prctl():
    prctl = ctypes.CDLL(None, use_errno=True).prctl
    prctl.restype = ctypes.c_int
    prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong]
    return prctl


def die_with_parent_preexec():
    """preexec_fn of a child: it dies with this process (the function is looked up before fork,
    so the child only makes the system call)."""
    prctl, me = _libc_prctl(), os.getpid()
    return lambda: _set_pdeathsig(prctl, me)


def die_with_parent():
    """This process gets SIGTERM when its parent dies (exits now if the parent is gone already)."""
    _set_pdeathsig(_libc_prctl(), os.getppid())


def lock_folder(d):
    """Take the folder's writer lock (held until the file is closed or this process exits, and
    by any child that inherited it); returns the open file, or raises RuntimeError naming the
    holder."""
    fh = open(pathlib.Path(d) / LOCK, "a+")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        fh.seek(0)
        holder = fh.read().strip() or "unknown"
        fh.close()
        raise RuntimeError(f"its {LOCK} is held by pid {holder}")
    fh.seek(0)
    fh.truncate()
    fh.write(f"{os.getpid()}\n")
    fh.flush()
    return fh


def lock_holder(d):
    """The pid (as written) of a live writer holding folder d's lock, else None."""
    p = pathlib.Path(d) / LOCK
    if not p.exists():
        return None
    with open(p, "r") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return fh.read().strip() or "unknown"
        fcntl.flock(fh, fcntl.LOCK_UN)
    return None


def write_json(path, obj):
    """Written whole or not at all: a reader never sees half a result."""
    path = pathlib.Path(path)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(obj, indent=1))
    os.replace(tmp, path)


def file_sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


# ---------------------------------------------------------------------------------- runner --
class Case:
    """One case for run_cases.

    name     its key in the returned states (and in messages)
    folder   where it runs (made by the runner; its working directory)
    params   what a finished result must match to be reused (JSON-able dict)
    argv     the command
    env      its environment (default: this one with OMP_NUM_THREADS=1)
    out      file of its stdout and stderr, in the folder
    finish   None: the command itself writes result.json ({"status": "ok", "params": ...});
             else a function(folder) -> dict, called after a clean exit, whose items go into the
             result.json the runner writes (with status, params, build, wall_s)
    lock     True: the runner takes the folder's lock and hands it to the command (it holds it
             while it lives); False: the command takes it itself
    watch    None or a function(folder) -> a progress line or None, polled while it runs"""

    def __init__(self, name, folder, params, argv, env=None, out="run.out", finish=None, lock=True, watch=None):
        self.name, self.folder, self.params, self.argv = name, pathlib.Path(folder), params, list(argv)
        self.env = env if env is not None else dict(os.environ, OMP_NUM_THREADS="1")
        self.out, self.finish, self.lock, self.watch = out, finish, lock, watch


def build_difference(recorded, current):
    """'' when the recorded build is the current one, else what differs, in words. Where both
    name the plugin's sources (plugin_source_sha256) and they agree, the plugin's bytes may differ
    (the same sources rebuilt elsewhere); otherwise the bytes decide."""
    if not recorded:
        return "none recorded"
    diff = []
    names = {"plugin_sha256": "plugin sha256", "plugin_source_sha256": "plugin sources sha256",
             "lammps_version": "LAMMPS", "lammps": "LAMMPS"}
    src = recorded.get("plugin_source_sha256")
    same_sources = src is not None and src == current.get("plugin_source_sha256")
    for k in dict.fromkeys(list(current) + list(recorded)):
        if same_sources and k == "plugin_sha256":
            continue    # the same sources, rebuilt: other bytes are the same build
        if k == "plugin_source_sha256" and k not in recorded:
            continue    # a result from before the sources were recorded: its bytes decide
        a, b = recorded.get(k), current.get(k)
        if a != b:
            short = (lambda v: str(v)[:12]) if k.endswith("sha256") else str
            diff.append(f"{names.get(k, k)} {short(a)} (now {short(b)})")
    return ", ".join(diff)


def params_difference(recorded, current, prefix=""):
    """What differs between two parameter dicts, in words ('dx 0.004 (now 0.002)')."""
    diff = []
    recorded = recorded or {}
    for k in dict.fromkeys(list(current) + list(recorded)):
        a, b = recorded.get(k), current.get(k)
        if isinstance(a, dict) and isinstance(b, dict):
            diff += params_difference(a, b, f"{prefix}{k}.")
        elif a != b:
            def txt(v):
                return "unset" if v is None else (str(v)[:12] if str(k).endswith("sha256") else str(v))
            diff.append(f"{prefix}{k} {txt(a)} (now {txt(b)})")
    return diff


def _canonical(canon, recorded):
    """recorded (a result's build or parameters) through canon, where both are there."""
    return canon(recorded) if canon and recorded else recorded


def state_of(folder, params, build=None, canon=None, canon_params=None):
    """'running' (its writer holds the lock), 'done', 'failed', 'partial', 'new', 'mismatch'
    (other parameters) or 'rebuilt' (a result of another build than build: a dict, or a function
    returning it, asked only for a result to reuse; not checked when None) of a case folder.
    canon: applied to the result's recorded build before the comparison (a study's equivalences
    of builds, pericrack.studies.builds.canonical_build, as build applies them to the current);
    canon_params: applied to the result's recorded parameters before they are compared with params
    (a study's equivalences of decks, pericrack.studies.builds.recorded_deck_canon)."""
    d = pathlib.Path(folder)
    if lock_holder(d):
        return "running"
    r = d / RESULT
    if r.exists():
        try:
            res = json.loads(r.read_text())
        except ValueError:
            return "failed"
        if res.get("status") == "ok":
            if _canonical(canon_params, res.get("params")) != params:
                return "mismatch"
            if build is None:
                return "done"
            recorded = _canonical(canon, res.get("build"))
            return "rebuilt" if build_difference(recorded, build() if callable(build) else build) else "done"
        return "failed"
    return "partial" if d.exists() else "new"


def move_aside(d):
    """Rename folder d to d.old-<time> (never deleted); returns the new path."""
    d = pathlib.Path(d)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    dest = d.with_name(f"{d.name}.old-{stamp}")
    n = 1
    while dest.exists():
        dest = d.with_name(f"{d.name}.old-{stamp}-{n}")
        n += 1
    d.rename(dest)
    return dest


def _hms(s):
    s = int(round(s))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class Progress:
    """Cases done / running / left, elapsed and estimated remaining time (see the module doc)."""

    def __init__(self, total, reused, jobs, clock=time.time):
        self.total, self.reused, self.jobs, self.clock = total, reused, max(1, jobs), clock
        self.t0 = clock()
        self.durations = []
        self.started = {}

    def start(self, name):
        self.started[name] = self.clock()

    def finish(self, name):
        self.durations.append(self.clock() - self.started.pop(name))

    def remaining(self, left):
        """Estimated seconds until every case ran (None before the first finished)."""
        if not self.durations:
            return None
        mean = sum(self.durations) / len(self.durations)
        now = self.clock()
        busy = len(self.started) + left
        if busy == 0:
            return 0.0
        work = mean * busy - sum(min(mean, now - t) for t in self.started.values())
        return max(0.0, work) / min(self.jobs, busy)

    def line(self, left):
        done = self.reused + len(self.durations)
        eta = self.remaining(left)
        return (f"{done}/{self.total} done ({self.reused} reused), {len(self.started)} running, {left} left; "
                f"elapsed {_hms(self.clock() - self.t0)}, remaining "
                + ("unknown until a case finished" if eta is None else f"about {_hms(eta)}"))


def run_cases(cases, jobs=1, force=False, accept_build=False, build=None, echo=print, poll=1.0, tag="[sweep]",
              rerun_hint="another results folder", engine=None, canon=None, canon_params=None):
    """Run the cases not finished yet, jobs side by side; returns {name: 'done' | 'ran' | 'failed'}.

    engine: where the cases run (pericrack.run.engines: None or 'local' this machine's processes,
    'dask:ADDRESS' a dask.distributed cluster's workers, or an engine object); the checks below
    and result.json are the runner's whatever the engine.

    build: the current build (dict, or a function returning it, asked once and only to reuse a
    result); None: not checked; canon, canon_params: applied to a result's recorded build and
    parameters first (state_of). A finished result with other parameters or of another build
    raises RuntimeError naming what differs, unless force (moved aside, run again); accept_build
    keeps a result of another build as done. A folder whose writer still runs raises RuntimeError.
    A failed case gets a result.json with status 'failed', its exit code and the tail of its
    output (and of log.lammps)."""
    cache = {}

    def current_build():
        if "b" not in cache:
            cache["b"] = build() if callable(build) else build
        return cache["b"]
    names = [c.name for c in cases]
    if len(set(names)) != len(names):
        raise ValueError("two cases with the same name: " + ", ".join(sorted({n for n in names if names.count(n) > 1})))
    todo, states = [], {}
    for c in cases:
        d = c.folder
        st = state_of(d, c.params, current_build if build is not None else None, canon, canon_params)
        if st == "running":
            raise RuntimeError(f"{d}: a worker (pid {lock_holder(d)}) still writes into it (it holds "
                               f"{d / LOCK}): not touched; stop that worker or let it finish first")
        if st == "done":
            states[c.name] = "done"
            continue
        if st == "rebuilt":
            why = build_difference(_canonical(canon, json.loads((d / RESULT).read_text()).get("build")),
                                   current_build())
            if accept_build:
                echo(f"{tag} {c.name}: finished result of another build ({why}) kept, as accepted")
                states[c.name] = "done"
                continue
            if not force:
                raise RuntimeError(f"{d} holds a finished result of another build: {why}; not reused; "
                                   f"use --force (force=True) to move it aside and run it again with this build, "
                                   f"or --accept-build (accept_build=True) to keep it as it is")
            echo(f"{tag} {c.name}: finished result of another build ({why}) moved to {move_aside(d)}")
        elif st == "mismatch":
            why = "; ".join(params_difference(_canonical(canon_params, json.loads((d / RESULT).read_text()).get("params")),
                                              c.params))
            if not force:
                raise RuntimeError(f"{d} holds a finished result with other parameters ({why}): not overwritten; "
                                   f"use --force (force=True) to move it aside and run again, or {rerun_hint}")
            echo(f"{tag} {c.name}: finished result with other parameters ({why}) moved to {move_aside(d)}")
        elif st in ("failed", "partial"):
            echo(f"{tag} {c.name}: earlier attempt ({st}) moved to {move_aside(d)}")
        todo.append(c)
    eng = engines.from_spec(engine) if engine is None or isinstance(engine, str) else engine
    try:
        return _run_todo(cases, todo, states, eng, eng.slots(jobs), current_build if build is not None else None,
                         echo, poll, tag)
    finally:
        if engine is None or isinstance(engine, str):
            eng.close()


def _run_todo(cases, todo, states, eng, jobs, current_build, echo, poll, tag):
    """run_cases' loop: start the cases of todo on the engine, jobs at a time, and collect them."""
    prog = Progress(len(cases), len(cases) - len(todo), jobs)
    where = "" if eng.name == "local" else f" on engine {eng.name}"
    echo(f"{tag} {len(cases)} case(s): {len(cases) - len(todo)} finished, {len(todo)} to run, {jobs} side by side"
         + where)
    running = {}
    last = {}
    while todo or running:
        while todo and len(running) < jobs:
            c = todo.pop(0)
            c.folder.mkdir(parents=True)
            (c.folder / "params.json").write_text(json.dumps(c.params, indent=1))
            lock = lock_folder(c.folder) if c.lock else None
            running[c.name] = (c, eng.start(c, lock, die_with_parent_preexec()), lock, time.time())
            prog.start(c.name)
            echo(f"{tag} start {c.name}  [{prog.line(len(todo))}]")
        time.sleep(poll)
        for name in list(running):
            c, handle, lock, ts = running[name]
            if c.watch:
                try:
                    msg = c.watch(c.folder)
                except (OSError, ValueError, KeyError):
                    msg = None
                if msg and last.get(name) != msg:
                    last[name] = msg
                    echo(f"{tag} {name}: {msg}")
            rc = eng.poll(handle, c.folder / c.out)
            if rc is None:
                continue
            del running[name]
            wall = time.time() - ts
            ok, why = rc == 0, None
            if ok and c.finish is not None:
                try:
                    extra = c.finish(c.folder)
                    write_json(c.folder / RESULT, {"status": "ok", "params": c.params,
                                                   "build": current_build() if current_build else None,
                                                   "wall_s": wall, **extra})
                except (OSError, ValueError) as e:
                    ok, why = False, f"its outputs could not be collected: {e}"
            ok = ok and (c.folder / RESULT).exists()
            if lock:
                lock.close()
            prog.finish(name)
            if ok:
                states[name] = "ran"
                echo(f"{tag} done  {name} in {wall:.0f} s  [{prog.line(len(todo))}]")
            elif rc == 3 and not c.lock:   # another worker holds the folder: not ours to write
                states[name] = "failed"
                echo(f"{tag} FAILED {name}: {(c.folder / c.out).read_text().strip()[-300:]}")
            else:
                # its own output, then the end of the LAMMPS log (where a deck's check says why)
                tail = (why + "\n" if why else "") + (c.folder / c.out).read_text()[-1500:]
                if (c.folder / "log.lammps").exists():
                    tail += "\n[log.lammps]\n" + (c.folder / "log.lammps").read_text()[-1500:]
                write_json(c.folder / RESULT, {"status": "failed", "params": c.params,
                                               "returncode": rc, "output_tail": tail})
                states[name] = "failed"
                errs = [l for l in tail.splitlines() if l.startswith("ERROR")]
                echo(f"{tag} FAILED {name} (exit {rc}{'; ' + why if why else ''})"
                     f"{': ' + errs[-1] if errs else ''}; see {c.folder / c.out}  [{prog.line(len(todo))}]")
    echo(f"{tag} finished in {_hms(time.time() - prog.t0)}")
    return states


# ------------------------------------------------------------------------------- collecting --
def read_thermo(path):
    """The thermo blocks of a LAMMPS log (one per run, thermo_style one/custom), each
    (column names, rows of floats); a run without thermo output is no block. A block starts
    after the 'Per MPI rank memory' line (its next line names the columns) and ends at 'Loop
    time of'; other lines inside it (warnings) are skipped."""
    runs, names, rows = [], None, []
    for line in pathlib.Path(path).read_text().splitlines():
        w = line.split()
        if line.startswith("Per MPI rank memory"):
            if names:
                runs.append((names, rows))     # a block without its end: a run cut short
            names, rows = [], []
            continue
        if names is None:
            continue
        if not names:
            names = w                           # the header line right after the memory line
            continue
        if line.startswith("Loop time of"):
            runs.append((names, rows))
            names, rows = None, []
            continue
        if len(w) == len(names):
            try:
                rows.append([float(v) for v in w])
            except ValueError:
                pass
    if names:
        runs.append((names, rows))              # a log cut short
    return [r for r in runs if r[1]]


def _pick_rows(values, row, what):
    if not values:
        raise ValueError(f"{what}: no rows")
    if row == "last":
        return values[-1]
    if row == "first":
        return values[0]
    if row == "all":
        return list(values)
    if isinstance(row, int):
        try:
            return values[row]
        except IndexError:
            raise ValueError(f"{what}: no row {row} ({len(values)} rows)") from None
    raise ValueError(f"row must be 'last', 'first', 'all' or an integer, not {row!r}")


def _column(names, name, what):
    if name not in names:
        raise ValueError(f"{what}: no column {name!r} (columns: {' '.join(names)})")
    return names.index(name)


class ave_time:
    """An output: column `column` of the fix ave/time file `file` (relative to the case
    folder), row 'last' (default), 'first', 'all' (a list) or an index."""

    def __init__(self, file, column, row="last"):
        self.file, self.column, self.row = file, column, row
        _pick_rows([0], row, "ave_time")      # a bad row is an error now, not after the runs

    def __call__(self, folder):
        p = pathlib.Path(folder) / self.file
        if not p.exists():
            raise ValueError(f"{p}: no such file (the deck's fix ave/time output)")
        names, rows = read_ave_time(p)
        k = _column(names, self.column, str(p))
        return _pick_rows([r[k] for r in rows], self.row, str(p))

    def __repr__(self):
        return f"ave_time({self.file!r}, {self.column!r}, row={self.row!r})"


class thermo:
    """An output: thermo column `column` (as the log's header names it, e.g. 'PotEng', 'c_tip[4]')
    of run `run` of log.lammps (-1 = the last run that printed thermo output), row 'last'
    (default), 'first', 'all' or an index."""

    def __init__(self, column, row="last", run=-1, log="log.lammps"):
        self.column, self.row, self.run, self.log = column, row, run, log
        _pick_rows([0], row, "thermo")

    def __call__(self, folder):
        p = pathlib.Path(folder) / self.log
        if not p.exists():
            raise ValueError(f"{p}: no such file")
        runs = read_thermo(p)
        if not runs:
            raise ValueError(f"{p}: no thermo output")
        try:
            names, rows = runs[self.run]
        except IndexError:
            raise ValueError(f"{p}: no run {self.run} ({len(runs)} runs with thermo output)") from None
        k = _column(names, self.column, f"{p} (thermo of run {self.run})")
        return _pick_rows([r[k] for r in rows], self.row, str(p))

    def __repr__(self):
        return f"thermo({self.column!r}, row={self.row!r}, run={self.run})"


def collect(folder, outputs):
    """{name: value} of the outputs; {name: error text} for those that failed."""
    vals, errs = {}, {}
    for name, fn in (outputs or {}).items():
        try:
            vals[name] = fn(folder)
        except (OSError, ValueError) as e:
            errs[name] = str(e)
    return vals, errs


# ------------------------------------------------------------------------------------ grid --
def seed_list(seeds):
    """Seeds as a list: None -> [], a count N -> 1..N, else the listed positive integers."""
    if seeds is None:
        return []
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        if seeds < 1:
            raise ValueError(f"seeds: a count must be at least 1, not {seeds}")
        return list(range(1, seeds + 1))
    out = []
    for s in seeds:
        if isinstance(s, bool) or not isinstance(s, int) or s < 1:
            raise ValueError(f"seeds: {s!r} is not a positive integer")
        if s in out:
            raise ValueError(f"seeds: {s} given twice")
        out.append(s)
    if not out:
        raise ValueError("seeds: an empty list (give None for no seed variable)")
    return out


def value_text(v):
    """How a value goes to LAMMPS (-var) and into names: repr of floats (no rounding)."""
    if isinstance(v, bool):
        raise ValueError(f"{v!r}: a boolean is not a LAMMPS variable value (give 0/1 or a string)")
    return repr(v) if isinstance(v, float) else str(v)


def _check_var_name(n, what):
    if not isinstance(n, str) or not _VAR_NAME.match(n):
        raise ValueError(f"{what}: {n!r} is not a LAMMPS variable name (letters, digits, underscores)")


def grid_points(grid, seeds=None, seed_var="seed"):
    """The cases' grid variables: a list of {name: value text}, the cartesian product of the value
    lists in the order given (the last name fastest), each with every seed (fastest of all)."""
    grid = dict(grid or {})
    for n, vals in grid.items():
        _check_var_name(n, "grid")
        if isinstance(vals, (str, bytes)) or not hasattr(vals, "__iter__"):
            raise ValueError(f"grid: the values of {n!r} must be a list, not {vals!r}")
        vals = [value_text(v) for v in vals]
        if not vals:
            raise ValueError(f"grid: no values for {n!r}")
        if len(set(vals)) != len(vals):
            raise ValueError(f"grid: a value of {n!r} given twice: {vals}")
        grid[n] = vals
    ks = seed_list(seeds)
    if ks:
        _check_var_name(seed_var, "seed_var")
        if seed_var in grid:
            raise ValueError(f"seed_var: {seed_var!r} is also a grid variable; give the seeds once")
        grid[seed_var] = [str(k) for k in ks]
    names = list(grid)
    return [dict(zip(names, combo)) for combo in itertools.product(*grid.values())]


def case_name(point):
    """Folder name of a grid point: name=value pairs joined by '_' (characters other than
    letters, digits, '.', '+', '-' and '=' replaced by '~' plus a short hash of the point)."""
    if not point:
        return "case"
    raw = "_".join(f"{k}={v}" for k, v in point.items())
    safe = re.sub(r"[^A-Za-z0-9.+=_-]", "~", raw)
    if safe != raw or len(safe) > 200:
        safe = safe[:180] + "~" + hashlib.sha256(raw.encode()).hexdigest()[:10]
    return safe


# ---------------------------------------------------------------------------- deck sweeps --
def deck_label(deck):
    """A deck's short name: in.block -> block, kw.in -> kw."""
    name = pathlib.Path(deck).name
    if name.startswith("in.") and len(name) > 3:
        return name[3:]
    return pathlib.Path(name).stem or name


class DeckSweep:
    """A LAMMPS deck over a grid of variables and seeds (module doc).

    deck      the input file (run with -in, its absolute path)
    grid      {variable: [values]}: the cartesian product is swept (values go to -var as text;
              floats as repr, so 0.1 stays 0.1)
    seeds     a count N (1..N), a list of positive integers, or None (no seed variable)
    seed_var  the deck's variable that gets the seed (default 'seed')
    fixed     {variable: value} every case gets (part of the parameters: a change is a mismatch)
    results   folder of the case folders (default ~/pericrack-results/<deck label>, in.block ->
              block, kw.in -> kw; the root
              can be set by $PERICRACK_RESULTS)
    outputs   {column name: thermo(...) | ave_time(...) | any function(folder) -> value}
    inputs    further files the deck reads (include, read_data, potentials): their sha256 is
              part of the parameters, so an edited include is not silently reused
    plugin    a plugin file: passed as -var plugin PATH, its sha256 recorded as part of the build
    np, jobs  MPI ranks per case; cases side by side (default: cores // np)
    lmp       the LAMMPS executable (default $LMP, else `lmp` on PATH)"""

    def __init__(self, deck, grid=None, seeds=None, results=None, seed_var="seed", fixed=None, outputs=None,
                 inputs=(), plugin=None, np=1, jobs=None, lmp=None):
        self.deck = pathlib.Path(deck).expanduser().resolve()
        if not self.deck.is_file():
            raise ValueError(f"deck: no such file {deck}")
        self.points = grid_points(grid, seeds, seed_var)
        self.seed_var = seed_var
        self.grid_vars = list(self.points[0]) if self.points and self.points[0] else []
        self.fixed = {}
        for k, v in (fixed or {}).items():
            _check_var_name(k, "fixed")
            if k in self.grid_vars:
                raise ValueError(f"fixed: {k!r} is also swept (grid or seed); give it once")
            self.fixed[k] = value_text(v)
        self.inputs = [pathlib.Path(p).expanduser().resolve() for p in inputs]
        for p in self.inputs:
            if not p.is_file():
                raise ValueError(f"inputs: no such file {p}")
        self.plugin = pathlib.Path(plugin).expanduser().resolve() if plugin else None
        if self.plugin is not None:
            if not self.plugin.is_file():
                raise ValueError(f"plugin: no such file {plugin}")
            if "plugin" in self.grid_vars or "plugin" in self.fixed:
                raise ValueError("plugin: the variable 'plugin' is also given in grid or fixed")
        self.outputs = dict(outputs or {})
        for k, fn in self.outputs.items():
            if not callable(fn):
                raise ValueError(f"outputs: {k!r} is not thermo(...), ave_time(...) or a function of the folder")
            if k in self.grid_vars or k in ("case", "state"):
                raise ValueError(f"outputs: the name {k!r} is taken by a grid variable or a table column")
        self.results = pathlib.Path(results).expanduser() if results else DEFAULT_ROOT / deck_label(self.deck)
        self.np = int(np)
        if self.np < 1:
            raise ValueError(f"np: at least 1 rank, not {np}")
        self.jobs_given = bool(jobs)
        self.jobs = int(jobs) if jobs else max(1, (os.cpu_count() or 1) // self.np)
        if self.jobs < 1:
            raise ValueError(f"jobs: at least 1, not {jobs}")
        self.lmp = lmp or os.environ.get("LMP") or shutil.which("lmp")
        if not self.lmp or not shutil.which(self.lmp):
            raise ValueError(f"lmp: no LAMMPS executable {self.lmp or 'lmp'} found: give lmp=PATH (--lmp), set $LMP, "
                             f"or put lmp on PATH (source the env.sh that tools/build.sh prints)")

    # ---- cases
    def variables(self, point):
        v = dict(point)
        v.update(self.fixed)
        if self.plugin is not None:
            v["plugin"] = str(self.plugin)
        return v

    def params(self, point):
        p = {"deck": self.deck.name, "deck_sha256": file_sha256(self.deck), "vars": self.variables(point)}
        if self.inputs:
            p["inputs_sha256"] = {str(f): file_sha256(f) for f in self.inputs}
        return p

    def build(self):
        b = {"lammps": lammps_version_line(self.lmp)}
        if self.plugin is not None:
            b["plugin_sha256"] = file_sha256(self.plugin)
        return b

    def cases(self):
        """[(case name, grid point)] in sweep order."""
        return [(case_name(p), p) for p in self.points]

    def _case(self, name, point):
        argv = mpi_prefix(self.np) + [self.lmp, "-in", str(self.deck), "-log", "log.lammps", "-nocite"]
        for k, v in self.variables(point).items():
            argv += ["-var", k, v]
        outputs = self.outputs

        def finish(folder):
            vals, errs = collect(folder, outputs)
            return {"outputs": vals, "output_errors": errs}
        return Case(name, self.results.resolve() / name, self.params(point), argv, out="lammps.out", finish=finish)

    def states(self):
        """{case name: 'new' | 'done' | 'failed' | 'partial' | 'mismatch' | 'rebuilt' | 'running'}"""
        build = self.build()
        return {n: state_of(self.results / n, self.params(p), build) for n, p in self.cases()}

    def run(self, force=False, accept_build=False, echo=print, poll=0.5, engine=None):
        """Run what is not finished; {case name: 'ran' | 'done' | 'failed'} (run_cases; engine:
        where, pericrack.run.engines; on a cluster, jobs not given: as many as its threads)."""
        self.results.mkdir(parents=True, exist_ok=True)
        echo(f"[sweep] {self.deck.name}: {len(self.points)} case(s) in {self.results.resolve()}, "
             f"{self.np} rank(s) each")
        jobs = self.jobs if self.jobs_given or engine in (None, "local") else None
        return run_cases([self._case(n, p) for n, p in self.cases()], jobs, force, accept_build, self.build,
                         echo, poll, rerun_hint="another results folder (results=, --results)", engine=engine)

    # ---- table
    def rows(self):
        """One row per case: case, the grid variables, state, then the outputs collected from
        the case folder now (None where the case has not finished or an output failed)."""
        out = []
        for n, p in self.cases():
            d = self.results / n
            rec = {}
            if (d / RESULT).exists():
                try:
                    rec = json.loads((d / RESULT).read_text())
                except ValueError:
                    rec = {"status": "failed"}
            state = rec.get("status", "missing")
            if state == "ok" and rec.get("params") != self.params(p):
                state = "mismatch"
            row = {"case": n, **p, "state": state}
            vals, errs = collect(d, self.outputs) if state == "ok" else ({}, {})
            for k in self.outputs:
                row[k] = vals.get(k)
            row["errors"] = "; ".join(f"{k}: {e}" for k, e in errs.items())
            out.append(row)
        return out

    def write_tables(self, stem=None, rows=None):
        """<stem>.csv (every row) and <stem>.md (the rows, then mean ± sample std over seeds per
        point of the grid); stem defaults to results/<deck label> (in.block -> block, kw.in -> kw). Returns the two paths."""
        rows = self.rows() if rows is None else rows
        stem = pathlib.Path(stem) if stem else self.results / deck_label(self.deck)
        stem.parent.mkdir(parents=True, exist_ok=True)
        return write_tables(rows, stem, list(self.outputs), self.grid_vars,
                            over=self.seed_var if self.seed_var in self.grid_vars else None)


def _cell(v, nd=6):
    if v is None:
        return "-"
    if isinstance(v, list):
        return f"{len(v)} values, last {_cell(v[-1], nd)}" if v else "0 values"
    if isinstance(v, float):
        return f"{v:.{nd}g}"
    return str(v)


def write_tables(rows, stem, outputs, keys, over=None):
    """CSV and markdown of rows (dicts); keys = the grid columns, outputs = the value columns.
    Lists (row 'all') are JSON in the CSV. With over (a key, e.g. the seed variable) the
    markdown adds mean ± sample std of the numeric outputs over it, per value of the other keys."""
    stem = pathlib.Path(stem)
    csv_path, md_path = stem.with_suffix(".csv"), stem.with_suffix(".md")
    cols = ["case"] + list(keys) + ["state"] + list(outputs) + ["errors"]
    write_csv(csv_path, cols, [{c: json.dumps(v) if isinstance(v, list) else v for c, v in r.items()} for r in rows])
    shown = [c for c in cols if c != "errors"]
    lines = markdown(shown, [[_cell(r.get(c)) for c in shown] for r in rows])
    errs = [f"- {r['case']}: {r['errors']}" for r in rows if r.get("errors")]
    if errs:
        lines += ["", "Outputs that could not be read:", ""] + errs
    if over is not None:
        rest = [k for k in keys if k != over]
        groups = {}
        for r in rows:
            groups.setdefault(tuple(r.get(k) for k in rest), []).append(r)
        lines += ["", f"Mean ± sample standard deviation over {over} (cases = the finished ones):", ""]
        table = []
        for key, g in groups.items():
            ok = [r for r in g if r.get("state") == "ok"]
            cells = list(map(str, key)) + [str(len(ok))]
            for o in outputs:
                v = [r[o] for r in ok if isinstance(r.get(o), (int, float)) and not isinstance(r.get(o), bool)]
                if not v:
                    cells.append("-")
                    continue
                m = sum(v) / len(v)
                s = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else 0.0
                cells.append(f"{m:.6g} ± {s:.2g}" if len(v) > 1 else f"{m:.6g}")
            table.append(cells)
        lines += markdown(rest + ["cases"] + list(outputs), table)
    md_path.write_text("\n".join(lines) + "\n")
    return csv_path, md_path


# ------------------------------------------------------------------------------------- CLI --
def parse_seeds(tokens):
    """--seeds words: one number N = the count (seeds 1..N); several numbers or ranges A-B =
    exactly those seeds (a single seed K alone: K-K)."""
    if tokens is None:
        return None
    if len(tokens) == 1 and "-" not in tokens[0]:
        try:
            return int(tokens[0])
        except ValueError:
            raise ValueError(f"--seeds: {tokens[0]!r} is not a number") from None
    out = []
    for t in tokens:
        a, sep, b = t.partition("-")
        try:
            out += list(range(int(a), int(b) + 1)) if sep else [int(a)]
        except ValueError:
            raise ValueError(f"--seeds: {t!r} is not a number or a range A-B") from None
        if sep and int(b) < int(a):
            raise ValueError(f"--seeds: the range {t!r} is empty")
    return out


SEEDS_HELP = ("seeds: one number N = a count, seeds 1..N (--seeds 5); several numbers = exactly those "
              "(--seeds 1 2 7); ranges A-B too (--seeds 3-5 9; one seed K alone: --seeds K-K)")


def main(argv=None):
    desc = __doc__.split("\n\n")[0]
    ap = argparse.ArgumentParser(description=desc, epilog="Each subcommand has its own --help. docs/driver.md "
                                 "has the API and a worked example.")
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="{run,list,table}")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("deck", help="the LAMMPS input file (run as `lmp -in DECK` inside each case folder)")
    common.add_argument("--var", nargs="+", action="append", default=[], metavar=("NAME VALUE", "VALUE"),
                        help="a swept variable and its values, e.g. --var v 1.0 2.5; repeatable: the grid "
                             "is the cartesian product, the last --var varying fastest")
    common.add_argument("--fixed", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                        help="a variable every case gets (-var NAME VALUE); repeatable")
    common.add_argument("--seeds", nargs="+", metavar="K", help=SEEDS_HELP + "; default: no seed variable")
    common.add_argument("--seed-var", default="seed", help="the deck's variable that gets the seed (default seed)")
    common.add_argument("--results", help="folder of the case folders (default ~/pericrack-results/<deck label>: "
                                          "in.block -> block, kw.in -> kw; $PERICRACK_RESULTS sets the root)")
    common.add_argument("--thermo", action="append", default=[], metavar="COLUMN",
                        help="collect a thermo column of log.lammps (as its header names it, e.g. PotEng, "
                             "c_tip[4]), from the last run; repeatable; table column COLUMN")
    common.add_argument("--ave-time", nargs=2, action="append", default=[], metavar=("FILE", "COLUMN"),
                        help="collect a column of a fix ave/time file the deck writes (relative to the case "
                             "folder); repeatable; table column FILE:COLUMN")
    common.add_argument("--row", default="last", help="which row of each collected output: last (default), "
                                                      "first, all (a list) or a number (0 = first, -1 = last)")
    common.add_argument("--input", action="append", default=[], metavar="FILE",
                        help="a further file the deck reads (include, data, potential): an edit of it means "
                             "other parameters, as an edit of the deck; repeatable")
    common.add_argument("--plugin", help="a plugin file: passed as -var plugin PATH, its sha256 part of the "
                                         "build a reused result must match")
    common.add_argument("--lmp", help="the LAMMPS executable (default $LMP, else lmp on PATH)")
    common.add_argument("--np", type=int, default=1, help="MPI ranks per case (default 1)")
    common.add_argument("--jobs", type=int, help="cases side by side (default: cores // np)")
    common.add_argument("--out", help="path stem of the tables (default RESULTS/<deck label>: .csv and .md)")
    p = sub.add_parser("run", parents=[common], help="run the cases not finished yet, then write the tables",
                       description="Run every case not finished yet (finished ones with the same parameters "
                                   "and build are reused), then write the tables.")
    p.add_argument("--force", action="store_true", help="move aside finished results with other parameters "
                                                        "or of another build (kept as <case>.old-<time>) and run again")
    p.add_argument("--accept-build", action="store_true",
                   help="reuse finished results of another build (LAMMPS or plugin) as they are")
    p.add_argument("--engine", help="where the cases run: local (this machine, the default) or dask:ADDRESS (a dask.distributed scheduler; pericrack.run.engines)")
    sub.add_parser("list", parents=[common], help="the cases and their state", description="Each case and its "
                   "state: new, done, failed, partial, mismatch (other parameters), rebuilt (another build), running.")
    sub.add_parser("table", parents=[common], help="the tables from the finished cases only",
                   description="Write the tables (CSV and markdown) from the finished cases; runs nothing.")
    a = ap.parse_args(argv)
    try:
        grid = {}
        for v in a.var:
            if len(v) < 2:
                raise ValueError(f"--var {v[0]}: give the name and at least one value")
            if v[0] in grid:
                raise ValueError(f"--var {v[0]}: given twice")
            grid[v[0]] = v[1:]
        row = int(a.row) if a.row.lstrip("-").isdigit() else a.row
        outputs = {c: thermo(c, row=row) for c in a.thermo}
        outputs.update({f"{f}:{c}": ave_time(f, c, row=row) for f, c in a.ave_time})
        s = DeckSweep(a.deck, grid=grid, seeds=parse_seeds(a.seeds), results=a.results, seed_var=a.seed_var,
                      fixed=dict(a.fixed), outputs=outputs, inputs=a.input, plugin=a.plugin, np=a.np, jobs=a.jobs,
                      lmp=a.lmp)
        if a.cmd == "list":
            for n, st in s.states().items():
                print(f"{n:40s} {st}")
            return 0
        states = s.run(force=a.force, accept_build=a.accept_build, engine=a.engine) if a.cmd == "run" else {}
    except (ValueError, RuntimeError) as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 2
    csv_p, md_p = s.write_tables(a.out)
    print(md_p.read_text())
    print(f"[sweep] tables: {csv_p} {md_p}")
    failed = [n for n, st in states.items() if st == "failed"]
    if failed:
        print(f"[sweep] FAILED cases: {' '.join(failed)} (their result.json holds the end of the output)",
              file=sys.stderr)
        return 1
    return 0
