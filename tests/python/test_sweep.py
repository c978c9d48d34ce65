"""pericrack.run.sweep: a user's own deck (a tiny PMB block written here, not a Kalthoff-Winkler deck)
over a 2 x 2 grid of -var values and 2 seeds through the API; the table holds what the deck
computed; a second call reruns nothing; a changed variable is never silently reused."""
import csv
import json
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
from pericrack.run import sweep

from conftest import PERICRACK

# A block of n^3 particles (lattice sc, one spacing apart, the region half a spacing around
# them) translated at v along y. A uniform translation stretches no bond, so the centre of mass
# moves at v: after 20 steps of 1e-8 s it has moved 20e-8 v. The seed only jitters the particles
# (displace_atoms random): it moves the centre of mass at t = 0, not the displacement.
DECK = """\
variable n    index 4
variable v    index 1.0
variable seed index 1
variable dx   equal 0.001
units         si
atom_style    peri
atom_modify   map array
boundary      s s s
lattice       sc ${dx}
region        box block -0.5 $(v_n-0.5) -0.5 $(v_n-0.5) -0.5 $(v_n-0.5)
create_box    1 box
create_atoms  1 box
pair_style    peri/pmb
pair_coeff    * * 1.0e20 $(3.015*v_dx) 0.01 0.0
set           group all density 8000
set           group all volume $(v_dx^3)
displace_atoms all random 1e-6 1e-6 1e-6 ${seed} units box
velocity      all set 0 ${v} 0 units box
fix           nve all nve
variable      t equal time
variable      yc equal xcm(all,y)
variable      vy equal vcm(all,y)
variable      s equal ${seed}
fix           av all ave/time 5 1 5 v_t v_yc v_vy file vcm.txt format " %.15g"
thermo        5
thermo_style  custom step atoms v_s v_vy
timestep      1.0e-8
run           20
"""
STEPS, DT = 20, 1.0e-8


def quiet(*_):
    pass


def make(tmp_path, deck_text=DECK, **kw):
    deck = tmp_path / "in.block"
    if not deck.exists():
        deck.write_text(deck_text)
    args = dict(grid={"n": [3, 4], "v": [1.0, 2.5]}, seeds=[1, 7], results=tmp_path / "res",
                outputs={"natoms": sweep.thermo("Atoms"), "seed_seen": sweep.thermo("v_s"),
                         "vy": sweep.ave_time("vcm.txt", "v_vy"),
                         "y0": sweep.ave_time("vcm.txt", "v_yc", row="first"),
                         "y": sweep.ave_time("vcm.txt", "v_yc", row="all")},
                jobs=2)
    args.update(kw)
    return sweep.DeckSweep(deck, **args)


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sweep")
    s = make(tmp)
    log = []
    states = s.run(echo=log.append, poll=0.05)
    return tmp, s, states, log


def test_grid_and_seeds_run_each_case_in_its_folder(swept):
    tmp, s, states, log = swept
    names = [n for n, _ in s.cases()]
    assert names == [f"n={n}_v={v}_seed={k}" for n in (3, 4) for v in ("1.0", "2.5") for k in (1, 7)]
    assert states == {n: "ran" for n in names}
    for n in names:
        assert (tmp / "res" / n / "log.lammps").exists() and (tmp / "res" / n / "vcm.txt").exists()
    # progress with an ETA: every finish says how many are done and how long is left
    done = [l for l in log if l.startswith("[sweep] done")]
    assert len(done) == 8 and "8/8 done (0 reused), 0 running, 0 left" in done[-1]
    assert all("remaining about" in l for l in done)


def test_table_holds_what_the_deck_computed(swept):
    tmp, s, _, _ = swept
    rows = s.rows()
    assert len(rows) == 8
    y0 = {}
    for r in rows:
        n, v, k = int(r["n"]), float(r["v"]), int(r["seed"])
        assert r["state"] == "ok" and r["errors"] == ""
        assert r["natoms"] == n ** 3                       # the block's particle count
        assert r["seed_seen"] == k                         # the seed reached this case's LAMMPS
        assert r["vy"] == pytest.approx(v, rel=1e-12)       # a translation stays a translation
        assert len(r["y"]) == STEPS // 5 + 1 and r["y"][0] == r["y0"]
        assert r["y"][-1] - r["y"][0] == pytest.approx(v * STEPS * DT, rel=1e-6)
        y0[(n, v, k)] = r["y0"]
    # the seed jitters the particles: another seed, another start (same n and v)
    assert all(y0[(n, v, 1)] != y0[(n, v, 7)] for n in (3, 4) for v in (1.0, 2.5))
    csv_p, md_p = s.write_tables(tmp / "tables" / "block")
    table = list(csv.DictReader(open(csv_p)))
    assert [t["case"] for t in table] == [r["case"] for r in rows]
    assert [float(t["natoms"]) for t in table] == [27, 27, 27, 27, 64, 64, 64, 64]
    assert json.loads(table[0]["y"])[-1] == pytest.approx(rows[0]["y"][-1])
    md = md_p.read_text()
    assert "| n=3_v=2.5_seed=7 | 3 | 2.5 | 7 | ok | 27 | 7 | 2.5 |" in md
    # mean over the 2 seeds per grid point
    assert "| n | v | cases | natoms | seed_seen | vy | y0 | y |" in md
    assert "| 4 | 2.5 | 2 | 64 ± 0 | 4 ± 4.2 | 2.5 ± 0 |" in md


def test_second_call_reruns_nothing(swept):
    tmp, s, _, _ = swept
    stamps = {p: p.stat().st_mtime_ns for p in (tmp / "res").glob("*/log.lammps")}
    again = make(tmp)
    log = []
    assert set(again.run(echo=log.append, poll=0.05).values()) == {"done"}
    assert {p: p.stat().st_mtime_ns for p in (tmp / "res").glob("*/log.lammps")} == stamps
    assert any("8 finished, 0 to run" in l for l in log)
    assert set(again.states().values()) == {"done"}


def test_changed_variables_are_rerun_never_reused(swept, tmp_path):
    import shutil
    tmp, _, _, _ = swept
    copy = tmp_path / "res"
    shutil.copytree(tmp / "res", copy)
    # a new value of a grid variable: its cases run, the others are reused
    s = make(tmp, grid={"n": [3, 4], "v": [1.0, 4.0]}, results=copy)
    st = s.run(echo=quiet, poll=0.05)
    assert sorted(n for n, v in st.items() if v == "ran") == sorted(
        f"n={n}_v=4.0_seed={k}" for n in (3, 4) for k in (1, 7))
    assert sum(v == "done" for v in st.values()) == 4
    assert {r["case"]: r["vy"] for r in s.rows()}["n=4_v=4.0_seed=7"] == pytest.approx(4.0)
    # a variable every case gets, changed: the finished cases have other parameters; refused
    # with what differs, nothing moved or run
    s2 = make(tmp, grid={"n": [3]}, seeds=[1], results=copy, fixed={"v": 2.0})
    assert s2.run(echo=quiet, poll=0.05) == {"n=3_seed=1": "ran"}
    s3 = make(tmp, grid={"n": [3]}, seeds=[1], results=copy, fixed={"v": 3.0})
    assert s3.states() == {"n=3_seed=1": "mismatch"}
    with pytest.raises(RuntimeError, match=r"other parameters \(vars.v 2.0 \(now 3.0\)\): not overwritten"):
        s3.run(echo=quiet)
    assert s3.rows()[0]["state"] == "mismatch" and s3.rows()[0]["vy"] is None
    # force: the old folder is moved aside, the case runs with the new value
    assert s3.run(force=True, echo=quiet, poll=0.05) == {"n=3_seed=1": "ran"}
    assert s3.rows()[0]["vy"] == pytest.approx(3.0)
    assert len(list(copy.glob("n=3_seed=1.old-*"))) == 1
    # the deck itself edited: its cases are not reused either
    deck = tmp / "in.block"
    edited = make(tmp_path, deck_text=deck.read_text().replace("run           20", "run           25"),
                  results=copy)
    assert set(edited.states().values()) == {"mismatch"}
    with pytest.raises(RuntimeError, match="deck_sha256"):
        edited.run(echo=quiet)


def test_failed_case_is_recorded_with_the_lammps_error(tmp_path):
    s = make(tmp_path, grid={"n": [3]}, seeds=None, fixed={"v": "oops"}, outputs={})
    log = []
    assert s.run(echo=log.append, poll=0.05) == {"n=3": "failed"}
    rec = json.loads((tmp_path / "res" / "n=3" / "result.json").read_text())
    assert rec["status"] == "failed" and "ERROR" in rec["output_tail"]
    assert any(l.startswith("[sweep] FAILED n=3") and "ERROR" in l for l in log)
    assert s.rows()[0]["state"] == "failed"


@pytest.mark.parametrize("kw, msg", [
    (dict(grid={"n": 3}), "grid: the values of 'n' must be a list"),
    (dict(grid={"n": []}), "grid: no values for 'n'"),
    (dict(grid={"bad name": [1]}), "grid: 'bad name' is not a LAMMPS variable name"),
    (dict(seeds=[1, 1]), "seeds: 1 given twice"),
    (dict(seeds=0), "seeds: a count must be at least 1"),
    (dict(grid={"seed": [1]}, seeds=2), "seed_var: 'seed' is also a grid variable"),
    (dict(fixed={"n": 2}), "fixed: 'n' is also swept"),
    (dict(lmp="/nonexistent/lmp"), "lmp: no LAMMPS executable /nonexistent/lmp"),
    (dict(outputs={"x": 3}), "outputs: 'x' is not thermo"),
])
def test_bad_arguments_are_named(tmp_path, kw, msg):
    with pytest.raises(ValueError, match=msg.replace("(", r"\(").replace(")", r"\)")):
        make(tmp_path, **kw)


def test_collectors_say_what_is_missing(swept):
    tmp, s, _, _ = swept
    d = tmp / "res" / s.cases()[0][0]
    with pytest.raises(ValueError, match=r"no column 'v_vz' \(columns: TimeStep v_t v_yc v_vy\)"):
        sweep.ave_time("vcm.txt", "v_vz")(d)
    with pytest.raises(ValueError, match="no column 'PotEng'"):
        sweep.thermo("PotEng")(d)
    with pytest.raises(ValueError, match="row must be"):
        sweep.thermo("Atoms", row="middle")


def test_progress_estimate():
    now = [0.0]
    p = sweep.Progress(total=5, reused=1, jobs=2, clock=lambda: now[0])
    p.start("a")
    p.start("b")
    assert p.remaining(left=2) is None and "remaining unknown" in p.line(2)
    now[0] = 10.0
    p.finish("a")               # one case took 10 s; b has run 10 s of its 10; two more to go
    p.start("c")
    assert p.line(1).startswith("2/5 done (1 reused), 2 running, 1 left; elapsed 0:10")
    # b: 0 s of work left, c: 10 s, the last one 10 s, on 2 cores side by side
    assert p.remaining(left=1) == pytest.approx(10.0)


def test_cli_runs_a_deck_and_helps(tmp_path):
    (tmp_path / "in.block").write_text(DECK)
    cli = [*PERICRACK, "deck"]
    h = subprocess.run(cli + ["run", "--help"], capture_output=True, text=True)
    assert h.returncode == 0 and "--seeds" in h.stdout and "--var NAME VALUE" in h.stdout.replace("\n", " ")
    args = ["in.block", "--var", "n", "3", "4", "--seeds", "2", "--results", "res", "--thermo", "Atoms",
            "--ave-time", "vcm.txt", "v_vy", "--fixed", "v", "1.5"]
    out = subprocess.run(cli + ["run"] + args, capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert out.returncode == 0, out.stderr
    table = list(csv.DictReader(open(tmp_path / "res" / "block.csv")))
    assert [(t["n"], t["seed"], float(t["Atoms"]), float(t["vcm.txt:v_vy"])) for t in table] == [
        ("3", "1", 27, 1.5), ("3", "2", 27, 1.5), ("4", "1", 64, 1.5), ("4", "2", 64, 1.5)]
    lst = subprocess.run(cli + ["list"] + args, capture_output=True, text=True, cwd=tmp_path)
    assert lst.returncode == 0 and lst.stdout.count(" done") == 4
    # a user's mistake: a message naming the argument, no traceback
    bad = subprocess.run(cli + ["run", "in.block", "--seeds", "0"], capture_output=True, text=True, cwd=tmp_path)
    assert bad.returncode == 2 and "seeds" in bad.stderr and "Traceback" not in bad.stderr
    bad = subprocess.run(cli + ["run", "missing.in"], capture_output=True, text=True, cwd=tmp_path)
    assert bad.returncode == 2 and "deck: no such file missing.in" in bad.stderr and "Traceback" not in bad.stderr


def test_thermo_of_each_run_and_ave_time_vector_mode(tmp_path):
    """Two runs in one log: run=0 is the first block, -1 the last; a vector-mode fix ave/time
    file gives the rows of its last block."""
    deck = DECK.replace("run           20", "run           20\nvelocity      all set 0 0.5 0 units box\n"
                        "compute       com all com\n"
                        "fix           vec all ave/time 10 1 10 c_com mode vector file vec.txt format ' %.15g'\n"
                        "run           10")
    s = make(tmp_path, deck_text=deck, grid={"n": [3]}, seeds=None,
             outputs={"v_first": sweep.thermo("v_vy", row="all", run=0), "v_last": sweep.thermo("v_vy", row="all"),
                      "steps": sweep.thermo("Step", row="all")})
    assert s.run(echo=quiet, poll=0.05) == {"n=3": "ran"}
    r = s.rows()[0]
    assert r["v_first"] == [1.0] * 5 and r["v_last"] == [0.5] * 3 and r["steps"] == [20, 25, 30]
    d = tmp_path / "res" / "n=3"
    names, rows = sweep.read_ave_time(d / "vec.txt")
    # the last of its blocks (steps 20 and 30): the centre of mass at step 30, x y z
    assert names == ["Row", "c_com"] and [r[0] for r in rows] == [1, 2, 3]
    assert rows[1][1] == pytest.approx(sweep.ave_time("vcm.txt", "v_yc")(d), rel=1e-12)
    assert sweep.ave_time("vcm.txt", "TimeStep")(d) == 30
