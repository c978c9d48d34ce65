"""compute crack/tip against an independent oracle: bonds broken by a known geometry, damage,
threshold and seed-connected flood fill recomputed here in numpy (brute force)."""
import itertools
import math

import numpy as np
import pytest

from conftest import warnings_of
from peri_setup import HORIZON_RATIO, S0, block

DX = 0.002
NX, NY, NZ = 30, 12, 3
YC = 5.5                     # crack plane, between two lattice layers
SEED = (4.5, 5.4, 0.8)       # lattice units; off every symmetry plane, so no tip ties
THR = 0.2837                 # away from every ratio k/n of small integers
DT = 1.0e-7
NSTEP = 10                   # steps per stage
FIELDS = ["step", "time", "tx", "ty", "tz", "len", "path", "speed", "n", "tinit", "tedge"]

# ---------------------------------------------------------------- oracle (lattice units) ----------
SITES = np.array(list(itertools.product(range(NX), range(NY), range(NZ))), dtype=float)
OFFS = np.array([o for o in itertools.product(range(-3, 4), repeat=3)
                 if 0 < o[0] ** 2 + o[1] ** 2 + o[2] ** 2 <= HORIZON_RATIO ** 2], dtype=float)


def _bonds():
    """All (i, j) family pairs of the block as index arrays."""
    idx = {tuple(p): k for k, p in enumerate(SITES.astype(int))}
    ii, jj = [], []
    for k, p in enumerate(SITES.astype(int)):
        for o in OFFS.astype(int):
            j = idx.get((p[0] + o[0], p[1] + o[1], p[2] + o[2]))
            if j is not None:
                ii.append(k)
                jj.append(j)
    return np.array(ii), np.array(jj)


BI, BJ = _bonds()


def cut_by_segment(xa, xb):
    """Bonds crossing the plane y = YC at an x in [xa, xb] (through-thickness segment)."""
    p, q = SITES[BI], SITES[BJ]
    cross = (p[:, 1] - YC) * (q[:, 1] - YC) < 0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (YC - p[:, 1]) / (q[:, 1] - p[:, 1])
        xc = p[:, 0] + t * (q[:, 0] - p[:, 0])
    return cross & (xc >= xa) & (xc <= xb)


U_OPEN, W_RAMP, A_RAMP = 0.1, 6.0, 1.5     # lattice units


def ramp(s):
    return np.clip(s, 0.0, 1.0)


def opening(b):
    """Displacement (lattice units) that opens the plane y = YC by +-U_OPEN between two ramps:
    up from x = A_RAMP and down to zero at x = b, each over W_RAMP. The ramps are gentle
    (U/(2W) < S0), so only bonds across y = YC break and the front follows b."""
    x = SITES[:, 0]
    d = np.zeros_like(SITES)
    d[:, 1] = np.where(SITES[:, 1] > YC, 1.0, -1.0) * U_OPEN * ramp((b - x) / W_RAMP) * ramp((x - A_RAMP) / W_RAMP)
    return d


def broken_by(disp):
    """Bonds whose PMB stretch exceeds S0 under the displacement."""
    p, q = SITES[BI], SITES[BJ]
    r0 = np.linalg.norm(q - p, axis=1)
    r = np.linalg.norm(q + disp[BJ] - p - disp[BI], axis=1)
    return (r - r0) / r0 > S0


def damage(broken):
    n = np.bincount(BI, minlength=len(SITES))
    k = np.bincount(BI, weights=broken.astype(float), minlength=len(SITES))
    return k / n


def oracle_tip(dmg, link=1.5, capture=1.5, direction=None, seed=SEED):
    """Brute-force seed cluster; tie: lexicographically smallest site. Returns (tip, members)."""
    pts = SITES[dmg > THR]
    seed = np.array(seed)
    member = np.linalg.norm(pts - seed, axis=1) <= capture
    while True:
        d = np.linalg.norm(pts[:, None, :] - pts[None, member, :], axis=2)
        grown = member | (d <= link).any(axis=1)
        if grown.sum() == member.sum():
            break
        member = grown
    m = pts[member]
    if len(m) == 0:
        return seed, 0
    score = m @ np.asarray(direction, float) if direction is not None else np.linalg.norm(m - seed, axis=1)
    best = m[np.isclose(score, score.max(), rtol=0, atol=1e-12)]
    best = best[np.lexsort((best[:, 2], best[:, 1], best[:, 0]))]
    return best[0], len(m)


# ---------------------------------------------------------------- LAMMPS side ----------------------
def script(plugin, stages, compute_args="", extra=""):
    """stages: list of command blocks run before each `run NSTEP`; the compute prints every NSTEP."""
    s = block(NX, NY, NZ, dx=DX, plugin=plugin)
    # bonds (and their r0) are built from the current x on the first run: build them undeformed
    s += f"timestep {DT}\nthermo 1000\nrun 0\n"
    s += f"compute tip all crack/tip seed {SEED[0]} {SEED[1]} {SEED[2]} threshold {THR} {compute_args}\n"
    s += extra
    for k in range(1, 10):
        s += f"variable c{k} equal c_tip[{k}]\n"
    s += (f'fix pr all print {NSTEP} "$(step) $(time:%.15g) ${{c1}} ${{c2}} ${{c3}} ${{c4}} ${{c5}} '
          f'${{c6}} ${{c7}} ${{c8}} ${{c9}}" file tip.txt screen no\n')
    for st in stages:
        s += st + f"\nrun {NSTEP}\n"
    return s


def rows(workdir):
    out = []
    for line in (workdir / "tip.txt").read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        out.append(dict(zip(FIELDS, map(float, line.split()))))
    return out


def _ramp_expr(lo, w):
    """LAMMPS atom-style text for clamp((x - lo)/w, 0, 1), or with w < 0 clamp((lo - x)/|w|)."""
    e = f"((x-{lo * DX!r})/{w * DX!r})" if w > 0 else f"(({lo * DX!r}-x)/{-w * DX!r})"
    return f"({e}*({e}>0)*({e}<1)+({e}>=1))"


def open_stage(name, b, b_prev=None):
    """Move the atoms from opening(b_prev) to opening(b): PMB breaks the newly stretched bonds in
    the next force evaluation (the setup of the following run)."""
    grow = _ramp_expr(b, -W_RAMP) if b_prev is None else f"({_ramp_expr(b, -W_RAMP)}-{_ramp_expr(b_prev, -W_RAMP)})"
    expr = f"(2*(y>{YC * DX!r})-1)*{U_OPEN * DX!r}*{grow}*{_ramp_expr(A_RAMP, W_RAMP)}"
    return f"variable dy{name} atom {expr}\ndisplace_atoms all move 0 v_dy{name} 0 units box\n"


OPEN_B = [7.3, 10.3, 13.3, 17.3, 22.1, 28.2, 36.5]     # front of the opening after each stage


def opening_oracle():
    """Expected (tip, n) after each opening stage; a bond stays broken once broken."""
    broken = np.zeros(len(BI), bool)
    out = []
    for b in OPEN_B:
        broken |= broken_by(opening(b))
        out.append(oracle_tip(damage(broken)))
    return out


def opening_script(plugin):
    stages = [open_stage(k, b, OPEN_B[k - 1] if k else None) for k, b in enumerate(OPEN_B)]
    return script(plugin, stages)


def check_rows_against(rws, stages):
    """fix print writes at the setup of each run (after that stage's bonds broke) and at its end,
    so stage k gives two rows: step NSTEP*k (the same step as the previous run's last row) and
    NSTEP*(k+1). Checks every documented output against the oracle's tips; returns the rows'
    expected (t_init, t_edge)."""
    assert len(rws) == 2 * len(stages)
    seed = np.array(SEED) * DX
    hist_tip, hist_path, hist_time = seed, 0.0, None     # state as of the last earlier step
    last = None                                          # (step, tip, path, time) of last row
    t_init = t_edge = -1.0
    for r_i, r in enumerate(rws):
        k, second = divmod(r_i, 2)
        tip = np.asarray(stages[k][0], float) * DX
        n = stages[k][1]
        step = NSTEP * (k + second)
        assert r["step"] == step and r["time"] == pytest.approx(step * DT, rel=1e-12)
        got = np.array([r["tx"], r["ty"], r["tz"]])
        assert got == pytest.approx(tip, abs=1e-12), f"row {r_i}"
        assert r["n"] == n, f"row {r_i}"
        length = np.linalg.norm(tip - seed)
        assert r["len"] == pytest.approx(length, rel=1e-12, abs=1e-15)
        # history advances once per step: a second row on the same step restarts from the same base
        if last is not None and last[0] != step:
            hist_tip, hist_path, hist_time = last[1], last[2], last[3]
        hop = np.linalg.norm(tip - hist_tip)
        path = hist_path + hop
        speed = 0.0 if hist_time is None else hop / (r["time"] - hist_time)
        assert r["path"] == pytest.approx(path, rel=1e-12, abs=1e-15), f"row {r_i}"
        assert r["speed"] == pytest.approx(speed, rel=1e-9, abs=1e-9), f"row {r_i}"
        last = (step, tip, path, r["time"])
        if t_init < 0 and length > HORIZON_RATIO * DX:
            t_init = r["time"]
        near = [tip[0] <= 1.5 * DX, tip[0] >= (NX - 2.5) * DX, tip[1] <= 1.5 * DX, tip[1] >= (NY - 2.5) * DX]
        if t_edge < 0 and n > 0 and any(near):
            t_edge = r["time"]
        assert r["tinit"] == pytest.approx(t_init), f"row {r_i}"
        assert r["tedge"] == pytest.approx(t_edge), f"row {r_i}"
    return t_init, t_edge


def test_opening_crack_tip_length_speed(run, plugin):
    """A crack opened by a prescribed displacement, stage by stage: bonds break during the run."""
    log, wd = run(opening_script(plugin))
    rws = rows(wd)
    expected = opening_oracle()
    t_init, t_edge = check_rows_against(rws, expected)
    # physics: no crack before the opening is wide enough; then the tip trails the front of the
    # opening by less than the ramp width and only moves forward; the horizon-length threshold is
    # crossed on the first cracked stage, the edge (x = 29) only by the last stage
    assert expected[0][1] == 0 and rws[0]["n"] == 0 and rws[0]["tinit"] == -1
    for (tip, n), b in zip(expected[1:], OPEN_B[1:]):
        assert min(b, NX - 1) - W_RAMP <= tip[0] <= min(b, NX - 1)
    xs = [r["tx"] for r in rws]
    assert xs == sorted(xs) and xs[-1] == pytest.approx((NX - 1) * DX)
    assert t_init == pytest.approx(1 * NSTEP * DT)
    assert t_edge == pytest.approx((len(OPEN_B) - 1) * NSTEP * DT)
    # the speed at each stage's first row is the front's advance over the stage interval
    for k in range(2, len(OPEN_B)):
        adv = np.linalg.norm(np.array(expected[k][0]) - np.array(expected[k - 1][0])) * DX
        assert rws[2 * k]["speed"] == pytest.approx(adv / (NSTEP * DT), rel=1e-9)
        assert rws[2 * k + 1]["speed"] == 0.0


@pytest.mark.parametrize("nprocs", [1, 2])
def test_opening_with_a_precut_fix_sharing_its_counts(run, plugin, nprocs):
    """With a peri/precut fix defined (its crack outside the block cuts nothing), the compute takes
    each step's intact-partner counts from it instead of counting them again: the rows are the
    oracle's still, also at each run's setup, where bonds break at the step of the previous run's
    last row (a count of that row reused there would miss them), on 1 and 2 ranks."""
    stages = [open_stage(k, b, OPEN_B[k - 1] if k else None) for k, b in enumerate(OPEN_B)]
    stages[0] = "fix far all peri/precut segment 40.2 1.5 41.2 1.5 -1 3 units lattice\n" + stages[0]
    _, wd = run(script(plugin, stages), nprocs=nprocs)
    check_rows_against(rows(wd), opening_oracle())


def test_rank_counts_agree(run, plugin):
    """1, 2 and 4 ranks print the same numbers (the crack crosses the rank boundaries in x)."""
    outs = []
    for n in (1, 2, 4):
        _, wd = run(opening_script(plugin), nprocs=n)
        outs.append((wd / "tip.txt").read_text().splitlines()[1:])
    assert outs[0] == outs[1] == outs[2]
    assert float(outs[0][-1].split()[8]) > 20    # a real crack, not an empty answer


MAIN_X0 = 4.6     # start of the pre-cut main crack: no bond crosses y = YC exactly at x = 4.6


def precut_stages(main_ends, micro=(16.1, 21.1)):
    st = [f"fix m all peri/precut segment {micro[0]} {YC} {micro[1]} {YC} -1 3 units lattice\n"]
    st[0] += f"fix c0 all peri/precut segment {MAIN_X0} {YC} {main_ends[0]} {YC} -1 3 units lattice"
    for k, b in enumerate(main_ends[1:], 1):
        st.append(f"fix c{k} all peri/precut segment {MAIN_X0} {YC} {b} {YC} -1 3 units lattice")
    return st


def test_micro_crack_joins_main_crack(run, plugin):
    """An isolated micro-crack beside the main crack leaves the tip alone until the two join."""
    ends = [8.1, 11.1, 17.1]          # the last stage reaches the micro-crack (16.1 .. 21.1)
    _, wd = run(script(plugin, precut_stages(ends), "damage total"))
    rws = rows(wd)
    expected = []
    for b in ends:
        cut = cut_by_segment(16.1, 21.1) | cut_by_segment(MAIN_X0, b)
        expected.append(oracle_tip(damage(cut)))
    check_rows_against(rws, expected)
    # the micro-crack is cracked but apart: the tip stays at the main crack's front (row 2k+1 is
    # the end of stage k)
    micro_only = oracle_tip(damage(cut_by_segment(16.1, 21.1)), seed=(18.6, YC, 1.0))
    assert micro_only[1] > 0
    s0, s1, s2 = rws[1], rws[3], rws[5]
    assert s0["tx"] < 12 * DX and s1["tx"] < 14 * DX
    # after joining, the tip is at the far end of the micro-crack: one hop beyond the old front
    assert s2["tx"] > 19 * DX and s2["n"] > s1["n"] + micro_only[1] / 2
    assert rws[4]["speed"] >= (s2["tx"] - s1["tx"]) / (NSTEP * DT) * (1 - 1e-9)


def test_default_damage_ignores_precut_bonds(run, plugin):
    """Notches and micro-cracks cut before the run are not run damage: no crack, tip at the seed."""
    _, wd = run(script(plugin, precut_stages([11.1, 17.1])))
    for r in rows(wd):
        assert r["n"] == 0 and r["len"] == 0 and r["path"] == 0
        assert (r["tx"], r["ty"], r["tz"]) == pytest.approx(tuple(c * DX for c in SEED))
        assert r["tinit"] == -1 and r["tedge"] == -1


def test_precut_notch_then_run_damage(run, plugin):
    """A pre-cut notch ahead of the seed does not count; bonds broken by opening it later do."""
    notch = f"fix n all peri/precut segment 8.1 {YC} 12.1 {YC} -1 3 units lattice\n"
    _, wd = run(script(plugin, [notch, open_stage(0, 16.3)]))
    rws = rows(wd)
    r0, r1 = rws[1], rws[-1]     # ends of the two stages
    assert r0["n"] == 0
    cut = cut_by_segment(8.1, 12.1)
    broken = broken_by(opening(16.3)) & ~cut
    # run damage: broken bonds over the partners left after the cut
    n = np.bincount(BI, weights=(~cut).astype(float), minlength=len(SITES))
    k = np.bincount(BI, weights=broken.astype(float), minlength=len(SITES))
    tip, count = oracle_tip(np.where(n > 0, k / np.maximum(n, 1), 0.0))
    assert (r1["tx"], r1["ty"], r1["tz"]) == pytest.approx(tuple(tip * DX), abs=1e-12)
    assert r1["n"] == count


def test_direction_and_region(run, plugin):
    """direction picks the member farthest along it; region drops cracked particles outside it."""
    extra = (f"region half block INF 12.5 INF INF INF INF units lattice\n"
             f"compute d all crack/tip seed {SEED[0]} {SEED[1]} {SEED[2]} threshold {THR} direction 0 1 0\n"
             f"compute r all crack/tip seed {SEED[0]} {SEED[1]} {SEED[2]} threshold {THR} region half\n"
             f'fix pd all print {NSTEP} "$(c_d[1]:%.15g) $(c_d[2]:%.15g) $(c_d[3]:%.15g) '
             f'$(c_r[1]:%.15g) $(c_r[7]:%.15g)" file dr.txt screen no\n')
    _, wd = run(script(plugin, [open_stage(0, 20.3)], extra=extra))
    vals = [float(v) for v in (wd / "dr.txt").read_text().splitlines()[-1].split()]    # end of the run
    dmg = damage(broken_by(opening(20.3)))
    tip_d, _ = oracle_tip(dmg, direction=(0, 1, 0))
    assert vals[0:3] == pytest.approx(list(tip_d * DX), abs=1e-12)
    keep = np.where(SITES[:, 0] <= 12.5, dmg, 0.0)
    tip_r, n_r = oracle_tip(keep)
    assert vals[3] == pytest.approx(tip_r[0] * DX, abs=1e-12) and vals[3] <= 12.5 * DX
    assert vals[4] == n_r


def test_seed_outside_body_warns(run, plugin):
    s = block(NX, NY, NZ, dx=DX, plugin=plugin)
    s += "compute t all crack/tip seed 50 5.5 1\nthermo_style custom step c_t[4]\nrun 0\n"
    log, _ = run(s)
    assert any("seed" in w and "outside the body" in w for w in warnings_of(log))


BASE_BAD = [
    ("compute t all crack/tip", "missing seed"),
    ("compute t all crack/tip threshold 0.3", "missing seed"),
    ("compute t all crack/tip seed 1 2", "seed needs 3 values"),
    ("compute t all crack/tip seed 1 x 2", "seed: expects a number, not 'x'"),
    ("compute t all crack/tip seed 1 2 1 threshold abc", "threshold: expects a number, not 'abc'"),
    ("compute t all crack/tip seed 1 2 1 threshold 1.5", "threshold must be in [0,1)"),
    ("compute t all crack/tip seed 1 2 1 link 0", "link must be positive"),
    ("compute t all crack/tip seed 1 2 1 link", "link: needs 1 value"),
    ("compute t all crack/tip seed 1 2 1 edge -1", "edge must be non-negative"),
    ("compute t all crack/tip seed 1 2 1 region nowhere", "region nowhere does not exist"),
    ("compute t all crack/tip seed 1 2 1 direction 0 0 0", "direction: must be a non-zero vector"),
    ("compute t all crack/tip seed 1 2 1 damage some", "damage must be run, total or joined"),
    ("compute t all crack/tip seed 1 2 1 units cm", "units must be box or lattice"),
    ("compute t all crack/tip seed 1 2 1 faces xq", "faces must be a combination"),
    ("compute t all crack/tip seed 1 2 1 bogus 3", "Unknown compute crack/tip keyword 'bogus'"),
    ("compute t all crack/tip seed 1 2 1 threshold 0.2 threshold 0.4", "threshold: given twice"),
    ("compute t all crack/tip seed 1 2 1 seed 2 2 1", "seed: given twice"),
    ("compute t all crack/tip seed 1 2 1 faces x link 2 faces y", "faces: given twice"),
    ("compute t all crack/tip seed 1 2 1 units box units lattice", "units: given twice"),
]


@pytest.mark.parametrize("cmd,msg", BASE_BAD, ids=[m for _, m in BASE_BAD])
def test_bad_input(fails, plugin, cmd, msg):
    err = fails(block(6, 6, 3, dx=DX, plugin=plugin) + cmd + "\nrun 0\n")
    assert msg in err


def test_no_peri_pair_style(fails, plugin):
    s = block(6, 6, 3, dx=DX, plugin=plugin).replace("pair_style peri/pmb", "pair_style zero 0.01")
    s = "\n".join(l if not l.startswith("pair_coeff") else "pair_coeff * *" for l in s.splitlines()) + "\n"
    s += "compute t all crack/tip seed 1 2 1\nthermo_style custom step c_t[4]\nrun 0\n"
    assert "found no PERI_NEIGH fix" in fails(s)


def test_lattice_units_need_lattice(fails, plugin):
    s = block(6, 6, 3, dx=DX, plugin=plugin) + "lattice none 1.0\ncompute t all crack/tip seed 1 2 1\n"
    assert "units lattice needs a lattice command" in fails(s)


def test_run_damage_without_its_precut_fixes_is_refused(run, fails, plugin):
    """Run damage leaves out the precut fixes' cuts; once those fixes are gone (unfix, or not
    defined again after read_restart) the notch counted as damage of the run, silently."""
    notch = f"fix n all peri/precut segment 8.1 {YC} 12.1 {YC} -1 3 units lattice\n"
    s = script(plugin, [notch], "damage run")
    msg = fails(s + "unfix n\nrun 1\n")
    assert "damage run, but the peri/precut fixes of earlier runs are gone" in msg
    _, wd = run(s + "write_restart r.bin\n")
    again = (f"plugin load {plugin}\nread_restart {wd / 'r.bin'}\nlattice sc {DX}\n"
             f"compute tip all crack/tip seed {SEED[0]} {SEED[1]} {SEED[2]} threshold {THR} damage run\n"
             "thermo_style custom step c_tip[7]\n")
    msg = fails(again + "run 1\n")
    assert "the restart file's peri/precut fix n is not defined again" in msg
    run(again.replace("compute tip", notch + "compute tip") + "run 1\n")


def test_restart_keeps_crack_restarts_history(run, plugin):
    """Broken bonds come back from the restart file, the compute's history does not (documented):
    the tip is right at once, the path starts again from the seed, initiation is re-detected."""
    stages = [open_stage(k, b, OPEN_B[k - 1] if k else None) for k, b in enumerate(OPEN_B[:4])]
    first = script(plugin, stages) + "write_restart crack.restart\n"
    _, wd = run(first)
    before = rows(wd)[-1]
    second = (f"plugin load {plugin}\nread_restart {wd / 'crack.restart'}\n"
              f"lattice sc {DX}\n"
              f"compute tip all crack/tip seed {SEED[0]} {SEED[1]} {SEED[2]} threshold {THR}\n"
              f"variable a equal c_tip[1]\nvariable l equal c_tip[4]\nvariable p equal c_tip[5]\n"
              f"variable n equal c_tip[7]\nvariable ti equal c_tip[8]\n"
              f'fix pr all print {NSTEP} "$(time:%.15g) ${{a}} ${{l}} ${{p}} ${{n}} ${{ti}}" file after.txt screen no\n'
              f"run {NSTEP}\n")
    _, wd2 = run(second)
    t, a, length, path, n, ti = map(float, (wd2 / "after.txt").read_text().splitlines()[1].split())
    assert a == pytest.approx(before["tx"], abs=1e-12) and n == before["n"]
    assert length == pytest.approx(before["len"]) and path == pytest.approx(length)
    assert before["path"] > before["len"] or before["path"] == pytest.approx(before["len"])
    # initiation is re-detected at the first invocation (this host's read_restart does not restore
    # the elapsed time, so thermo `time` and this time start again from 0)
    assert ti == pytest.approx(t) and ti >= 0


@pytest.mark.parametrize("mode", ["joined", "run"])
def test_crack_running_into_a_precut_micro_crack(run, plugin, mode):
    """A crack opened during the run reaches a pre-cut micro-crack on its path. With `damage
    joined` the micro-crack then belongs to the crack (tip jumps to its far end) but leaves the tip
    alone before; with `damage run` its faces never count, so the tip stays at the opened front."""
    micro = f"fix m all peri/precut segment 16.1 {YC} 21.1 {YC} -1 3 units lattice\n"
    stages = [micro + open_stage(0, 7.3), open_stage(1, 13.3, 7.3), open_stage(2, 17.3, 13.3)]
    _, wd = run(script(plugin, stages, f"damage {mode}"))
    rws = rows(wd)
    s0, s1, s2 = rws[1], rws[3], rws[5]
    assert s0["tx"] < 9 * DX and s1["tx"] < 15 * DX          # micro-crack isolated: ignored
    if mode == "joined":
        assert s2["tx"] >= 20 * DX - 1e-12     # the far face of the micro-crack (ends at 21.1)
    else:
        assert 15 * DX < s2["tx"] < 19 * DX
