"""pericrack.cli: a result is tied to the plugin build and the host LAMMPS that made it,
a worker dies with its driver, and a result folder has one writer. Tiny runs (4 mm plate)."""
import hashlib
import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
from pericrack import cli as drv
from pericrack.run import worker as kw_worker   # the build a result records

from conftest import PERICRACK

LONG = 2000         # samples of a run that is killed long before it would end (about 5 s per 100)


def quiet(*_):
    pass


def plugin_copy(tmp_path, monkeypatch):
    """A private copy of the plugin, used by the driver and its workers."""
    src = pathlib.Path(os.environ.get("PERICRACK_PLUGIN", ROOT / "build" / "pericrackplugin.so"))
    dst = tmp_path / "plugin" / "pericrackplugin.so"
    dst.parent.mkdir()
    shutil.copy(src, dst)
    monkeypatch.setattr(kw_worker, "PLUGIN", dst)
    return dst


def host_version():
    import lammps
    lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    v = lmp.version()
    lmp.close()
    return v


def first_run(tmp_path, monkeypatch):
    so = plugin_copy(tmp_path, monkeypatch)
    res = tmp_path / "res"
    assert drv.run_cases(["reference"], dx=0.004, results=res, nsample=1, echo=quiet, poll=0.1) == \
        {"reference": "ran"}
    return so, res, json.loads((res / "reference" / "result.json").read_text())


def test_result_records_the_build(tmp_path, monkeypatch):
    so, res, first = first_run(tmp_path, monkeypatch)
    # what the worker itself ran with: the bytes of the plugin it loaded and the host's version
    assert first["build"]["plugin_sha256"] == hashlib.sha256(so.read_bytes()).hexdigest()
    assert first["build"]["lammps_version"] == host_version()
    # same build: reused
    assert drv.run_cases(["reference"], dx=0.004, results=res, nsample=1, echo=quiet) == {"reference": "done"}


def test_result_of_another_build_is_not_reused(tmp_path, monkeypatch):
    so, res, first = first_run(tmp_path, monkeypatch)
    # the plugin rebuilt with other code (other bytes; trailing bytes leave an ELF file loadable)
    with open(so, "ab") as fh:
        fh.write(b"rebuilt" * 8)
    with pytest.raises(RuntimeError, match="another build.*plugin") as err:
        drv.run_cases(["reference"], dx=0.004, results=res, nsample=1, echo=quiet)
    assert "--force" in str(err.value) and "--accept-build" in str(err.value)
    # accepted on request, unchanged
    assert drv.run_cases(["reference"], dx=0.004, results=res, nsample=1, echo=quiet, accept_build=True) == \
        {"reference": "done"}
    assert json.loads((res / "reference" / "result.json").read_text()) == first
    # the command line refuses too, with the message and without a traceback
    env = dict(os.environ, PERICRACK_PLUGIN=str(so))
    cli = subprocess.run([*PERICRACK, "run", "reference", "--dx", "0.004", "--nsample", "1",
                          "--results", str(res)], capture_output=True, text=True, env=env, timeout=120)
    assert cli.returncode == 2 and "another build" in cli.stderr and "Traceback" not in cli.stderr
    # --force redoes it with the new build and keeps the old result aside
    assert drv.run_cases(["reference"], dx=0.004, results=res, nsample=1, echo=quiet, poll=0.1, force=True) == \
        {"reference": "ran"}
    new = json.loads((res / "reference" / "result.json").read_text())
    assert new["build"]["plugin_sha256"] == hashlib.sha256(so.read_bytes()).hexdigest() != \
        first["build"]["plugin_sha256"]
    assert len([p for p in res.iterdir() if p.name.startswith("reference.old-")]) == 1
    # another host LAMMPS version (same plugin bytes): refused as well
    monkeypatch.setattr(kw_worker, "lammps_version", lambda: 20000101)
    with pytest.raises(RuntimeError, match="another build.*LAMMPS"):
        drv.run_cases(["reference"], dx=0.004, results=res, nsample=1, echo=quiet)


def test_a_rebuild_of_the_same_sources_is_reused(tmp_path, monkeypatch):
    """The plugin's sources (its .source sidecar) identify it across rebuilds: other bytes of the
    same sources (another machine, another build folder) reuse a result, other sources do not."""
    so = plugin_copy(tmp_path, monkeypatch)
    side = pathlib.Path(str(so) + ".source")
    side.write_text("a" * 64 + "\n")
    res = tmp_path / "res"
    assert drv.run_cases(["reference"], dx=0.004, results=res, nsample=1, echo=quiet, poll=0.1) == \
        {"reference": "ran"}
    first = json.loads((res / "reference" / "result.json").read_text())
    assert first["build"]["plugin_source_sha256"] == "a" * 64
    with open(so, "ab") as fh:
        fh.write(b"rebuilt" * 8)
    assert drv.run_cases(["reference"], dx=0.004, results=res, nsample=1, echo=quiet) == {"reference": "done"}
    side.write_text("b" * 64 + "\n")
    with pytest.raises(RuntimeError, match="another build.*plugin sources"):
        drv.run_cases(["reference"], dx=0.004, results=res, nsample=1, echo=quiet)
    # without a sidecar (a copy of the plugin alone) the bytes decide again: refused
    side.unlink()
    with pytest.raises(RuntimeError, match="another build.*plugin sha256"):
        drv.run_cases(["reference"], dx=0.004, results=res, nsample=1, echo=quiet)


def test_the_build_names_the_sources_it_was_linked_from():
    """build/pericrackplugin.so.source is the sha256 over src-plugin/ and CMakeLists.txt as they
    are now (cmake/source_id.cmake's definition, recomputed here): the test suite's plugin is
    not stale."""
    so = pathlib.Path(os.environ.get("PERICRACK_PLUGIN", ROOT / "build" / "pericrackplugin.so"))
    side = pathlib.Path(str(so) + ".source")
    if not side.exists():
        pytest.skip(f"{side}: the plugin was not built by this checkout's CMakeLists.txt")
    files = sorted([p.relative_to(ROOT).as_posix() for p in (ROOT / "src-plugin").rglob("*") if p.is_file()] +
                   ["CMakeLists.txt"])
    listing = "".join(f"{f} {hashlib.sha256((ROOT / f).read_bytes()).hexdigest()}\n" for f in files)
    assert side.read_text().strip() == hashlib.sha256(listing.encode()).hexdigest()
    assert kw_worker.plugin_source_sha256(so) == side.read_text().strip()


def test_result_without_a_recorded_build_is_not_reused(tmp_path, monkeypatch):
    """A result written before builds were recorded cannot prove it matches this build."""
    plugin_copy(tmp_path, monkeypatch)
    d = tmp_path / "reference"
    d.mkdir()
    params = drv.case_params("reference", 0.004, 1)
    (d / "result.json").write_text(json.dumps({"status": "ok", "params": params}))
    with pytest.raises(RuntimeError, match="another build.*none recorded"):
        drv.run_cases(["reference"], dx=0.004, results=tmp_path, nsample=1, echo=quiet)


# ----------------------------------------------------------------- processes and writers --
def worker_pids(marker):
    """Live (not zombie) processes whose command line holds marker and the worker's entry."""
    pids = []
    for p in pathlib.Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        try:
            cmd = (p / "cmdline").read_bytes().split(b"\0")
            state = (p / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if b"_worker" in cmd and any(marker.encode() in c for c in cmd) and state != "Z":
            pids.append(int(p.name))
    return pids


def wait_for(cond, timeout, what):
    t0 = time.time()
    while time.time() - t0 < timeout:
        v = cond()
        if v:
            return v
        time.sleep(0.1)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def sample_of(d):
    try:
        return json.loads((d / "progress.json").read_text())["sample"]
    except (OSError, ValueError, KeyError):
        return -1


def kill_all(pids):
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def test_worker_dies_with_its_driver_killed_by_sigkill(tmp_path):
    res = tmp_path / "res"
    env = dict(os.environ, PERICRACK_PLUGIN=str(kw_worker.PLUGIN))
    driver = subprocess.Popen([*PERICRACK, "run", "reference", "--dx", "0.004",
                               "--nsample", str(LONG), "--results", str(res)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    pids = []
    try:
        wait_for(lambda: sample_of(res / "reference") >= 1, 120, "the worker's first sample")
        pids = worker_pids(str(res))
        assert len(pids) == 1
        driver.kill()
        driver.wait()
        wait_for(lambda: not worker_pids(str(res)), 15, f"the worker {pids} to die with its driver")
    finally:
        kill_all([driver.pid] + pids)
        driver.wait()


def start_worker(d, nsample=LONG):
    """A worker started by hand in folder d, as a driver would (cwd d)."""
    d.mkdir(parents=True, exist_ok=True)
    params = drv.case_params("reference", 0.004, nsample)
    env = dict(os.environ, PERICRACK_PLUGIN=str(kw_worker.PLUGIN), OMP_NUM_THREADS="1")
    out = open(d.parent / f"{d.name}.{time.time_ns()}.out", "w")
    proc = subprocess.Popen([sys.executable, "-m", "pericrack.run.worker", "_worker", json.dumps(params), str(d)], cwd=d,
                            stdout=out, stderr=subprocess.STDOUT, env=env)
    return proc, pathlib.Path(out.name)


class WorkerA:
    """A long worker started by hand in res/reference, past its first sample; killed on exit."""

    def __init__(self, tmp_path):
        self.res = tmp_path / "res"
        self.d = self.res / "reference"
        self.procs = []

    def __enter__(self):
        self.proc, _ = self.start()
        wait_for(lambda: sample_of(self.d) >= 1, 120, "worker A's first sample")
        return self

    def start(self):
        p, out = start_worker(self.d)
        self.procs.append(p)
        return p, out

    def __exit__(self, *exc):
        kill_all([p.pid for p in self.procs])
        for p in self.procs:
            p.wait()


def test_driver_leaves_the_folder_of_a_live_worker_alone(tmp_path):
    with WorkerA(tmp_path) as a:
        # an unfinished folder, as after a driver killed: the worker in it still runs, so the
        # driver neither moves it aside nor starts a second worker in it
        with pytest.raises(RuntimeError, match=f"worker \\(pid {a.proc.pid}\\) still writes"):
            drv.run_cases(["reference"], dx=0.004, results=a.res, nsample=1, echo=quiet)
        assert sorted(p.name for p in a.res.iterdir() if p.is_dir()) == ["reference"]


def test_second_worker_in_the_same_folder_refuses(tmp_path):
    with WorkerA(tmp_path) as a:
        b, b_out = a.start()
        try:
            rc = b.wait(timeout=30)
        except subprocess.TimeoutExpired:
            rc = None
        assert rc == 3, "the second worker ran"
        assert f"held by pid {a.proc.pid}" in b_out.read_text()
        assert a.proc.poll() is None


def test_folder_renamed_under_its_worker_keeps_its_one_writer(tmp_path):
    with WorkerA(tmp_path) as a:
        # renamed while it runs (as a driver moves an old attempt aside) and a new folder made at
        # the old path: the worker goes on writing into its own folder, never into the new one
        moved = a.res / "reference.moved"
        a.d.rename(moved)
        a.d.mkdir()
        k = sample_of(moved)
        wait_for(lambda: sample_of(moved) >= k + 2, 60, "worker A's samples in its renamed folder")
        assert list(a.d.iterdir()) == []
