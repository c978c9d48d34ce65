"""compute crack/tip seeded along a notch (`notch`), seeds off the lattice, and coalescence jumps,
on prescribed cracks: cracks cut by fix peri/precut segments added between short runs, so where
the crack starts, how long it is and when it joins a crack ahead are known from the cuts.

The notch is a zero-width cut (`damage ignore`, so its faces are not damage) on the plane
x = XN from its tip at y = YT up through the top of the block; the seed is its tip, half a
spacing off the lattice in x and in y (as the Kalthoff-Winkler seed is)."""
import numpy as np
import pytest

from peri_setup import block

DX = 0.002
DT = 1e-7
NSTEP = 10                    # steps per sample: 1 us
NAMES = ["tipx", "tipy", "tipz", "length", "path", "speed", "n", "tinit", "tedge", "arc", "vcont",
         "veff", "lcont", "ljump", "njump", "nbranch", "nbranchpt", "cr",
         "rootx", "rooty", "rootz", "along", "site", "jumpmax", "nswitch"]
XN, YT = 8.5, 10.5            # the notch plane and its tip (between columns and rows)
NX, NY = 36, 24


def table(wd, name="tip.txt"):
    rows = [l.split() for l in (wd / name).read_text().splitlines() if l.strip() and not l.startswith("#")]
    return [dict(zip(["step"] + NAMES, map(float, r))) for r in rows]


def at_cut_end(tipx, xend):
    """The tip is the last column cracked above the threshold: the columns within about a spacing
    of the cut's end have fewer of their bonds cut (about 0.2 damage), so it lies 1-2 spacings behind."""
    return (xend - 2) * DX <= tipx <= xend * DX


def notched(plugin, nz, computes):
    """The block with the notch cut, and the computes (name -> arguments after `crack/tip`), each
    written every sample to NAME.txt."""
    s = block(NX, NY, nz, dx=DX, plugin=plugin) + f"timestep {DT}\nfix 1 all nve\n"
    s += f"fix notch all peri/precut damage ignore segment {XN} {YT} {XN} {NY + 1} -1 {nz} units lattice\n"
    s += "run 0\n"
    for name, args in computes.items():
        s += f"compute {name} all crack/tip {args} units lattice\n"
        s += f"fix o{name} all ave/time {NSTEP} 1 {NSTEP} c_{name}[*] file {name}.txt format \" %.17g\"\n"
    return s


def grow(y, x0, adv, samples, z, tag):
    """Cut a crack along y from x0, adv spacings per sample, over z = z[0]..z[1] (a list of
    (x-from, z-range) switches may narrow the first part). Returns the script and the end x."""
    s, x = "", x0
    for k in range(samples):
        zlo, zhi = z(x)
        s += f"fix {tag}{k} all peri/precut segment {x} {y} {x + adv} {y} {zlo} {zhi} units lattice\n"
        s += f"run {NSTEP}\n"
        x += adv
    return s, x


# the flank crack: along y = YC from the notch plane outwards (+x), 0.4 spacings per us (800 m/s);
# its first cracked row is y = 15, 4.5 spacings (9 mm) above the notch tip
YC = 15.5
ROOT_ALONG = (15 - YT) * DX
SEED = f"seed {XN} {YT} 1 capture 2.5 damage total direction 1 0 0 thickness z"
NOTCH = f"{SEED} notch {XN} {NY} 1"
# the tip's own crack, shielded: 1.8 spacings from the tip along +x (arrested)
TIP_CRACK = f"fix tipcrack all peri/precut segment {XN} {YT} {XN + 1.8} {YT} -1 3 units lattice\n"


def flank_run(plugin, computes, samples=40, nz=3, z=None, tip_crack=True):
    s = notched(plugin, nz, computes) + (TIP_CRACK if tip_crack else "")
    cuts, xend = grow(YC, XN, 0.4, samples, z or (lambda x: (-1, nz)), "f")
    return s + cuts, xend


def test_crack_from_the_notch_flank_is_the_notchs_crack(run, plugin):
    s, xend = flank_run(plugin, {"pt": SEED, "nt": NOTCH})
    _, wd = run(s)
    pt, nt = table(wd, "pt.txt")[-1], table(wd, "nt.txt")[-1]
    # seeded at the tip only: the arrested tip crack, 9 mm below the macro-crack, is tracked
    assert pt["tipx"] <= (XN + 2.5) * DX and pt["site"] == 1 and pt["along"] == 0 and pt["nswitch"] == 0
    # seeded along the notch: the flank crack, rooted on the flank 9 mm above the tip
    assert nt["site"] == 2
    # first the tip's crack (the flank crack not yet past it), then the flank crack: one switch
    assert table(wd, "nt.txt")[0]["site"] == 1 and nt["nswitch"] == 1
    assert nt["along"] == pytest.approx(ROOT_ALONG, abs=1e-12)
    assert (nt["rootx"], nt["rooty"]) == pytest.approx(((XN + 0.5) * DX, 15 * DX), abs=1e-12)
    assert nt["tipy"] == pytest.approx(15 * DX, abs=1.01 * DX)          # on the crack line
    assert at_cut_end(nt["tipx"], xend)
    assert nt["arc"] == pytest.approx(nt["tipx"] - nt["rootx"], abs=1e-12)    # straight, root to tip
    # grown at the imposed 800 m/s: no jump, all of it continuous
    assert nt["njump"] == 0 and nt["jumpmax"] == 0
    assert nt["lcont"] == pytest.approx(nt["arc"], abs=2.5 * DX)
    assert nt["nbranch"] == 1
    # the straight length is from the notch (the root on the flank is 0.5 spacings from it)
    assert nt["length"] == pytest.approx(np.hypot(nt["tipx"] - XN * DX, nt["tipz"] - DX), abs=1e-12)


def test_flank_crack_whose_root_stays_in_the_surface_layers(run, plugin):
    """The flank crack is cut in the bottom layers only for its first 3 spacings (a crack that
    starts at a corner of the flank), through the thickness beyond: it is still rooted on the
    flank, at its first column, not where it is first through."""
    nz = 5
    seed = f"seed {XN} {YT} 2 capture 2.5 damage total direction 1 0 0 thickness z notch {XN} {NY} 2"
    s, xend = flank_run(plugin, {"nt": seed}, samples=30, nz=nz, tip_crack=False,
                        z=lambda x: (-1, 1.25) if x < XN + 3 else (-1, nz))
    _, wd = run(s)
    t = table(wd, "nt.txt")
    last = t[-1]
    assert last["site"] == 2 and last["along"] == pytest.approx(ROOT_ALONG, abs=1e-12)
    assert last["rootx"] == pytest.approx((XN + 0.5) * DX, abs=1e-12)
    assert at_cut_end(last["tipx"], xend)
    assert last["arc"] == pytest.approx(last["tipx"] - last["rootx"], abs=1e-12)
    assert last["njump"] == 0
    # while it is in the bottom layers only, it has a root but no length
    early = [r for r in t if 0 < r["n"] and r["step"] <= 5 * NSTEP]
    assert early and all(r["arc"] == 0 and r["site"] == 2 for r in early)


def test_notch_seed_ranks_agree(run, plugin):
    outs = []
    for n in (1, 2, 4):
        s, _ = flank_run(plugin, {"nt": NOTCH}, samples=15)
        _, wd = run(s, nprocs=n)
        outs.append((wd / "nt.txt").read_text().splitlines()[2:])
    assert len(outs[0]) >= 15 and outs[0] == outs[1] == outs[2]
    assert float(outs[0][-1].split()[23]) == 2    # the flank crack, on every rank count


def straight(plugin, computes, micro="", x0=2.25, adv=0.5, samples=30, nx=NX, ny=12):
    """A crack cut along y = 5.5 from x = 0.5, growing `adv` spacings per sample (1000 m/s)."""
    s = block(nx, ny, 3, dx=DX, plugin=plugin) + f"timestep {DT}\nfix 1 all nve\n" + micro
    s += f"fix c0 all peri/precut segment 0.5 5.5 {x0} 5.5 -1 3 units lattice\nrun 0\n"
    for name, args in computes.items():
        s += f"compute {name} all crack/tip {args} damage total direction 1 0 0 thickness z units lattice\n"
        s += f"fix o{name} all ave/time {NSTEP} 1 {NSTEP} c_{name}[*] file {name}.txt format \" %.17g\"\n"
    cuts, xend = grow(5.5, x0, adv, samples, lambda x: (-1, 3), "c")
    return s + cuts, xend


def test_seed_half_a_spacing_off_the_lattice_in_x_and_y(run, plugin):
    """The same crack seeded on a particle (1, 5), half a spacing off in x, in y and in both: the
    same crack, path and tip; the arc from the root next to each seed to the end of the cut."""
    seeds = {"on": "seed 1 5 1", "offx": "seed 1.5 5 1", "offy": "seed 1 5.5 1", "offxy": "seed 1.5 5.5 1"}
    s, xend = straight(plugin, seeds, samples=24)
    _, wd = run(s)
    last = {k: table(wd, f"{k}.txt")[-1] for k in seeds}
    for k, r in last.items():
        assert at_cut_end(r["tipx"], xend), k
        assert r["rootx"] == pytest.approx(1 * DX, abs=1.01 * DX), k
        assert r["arc"] == pytest.approx(r["tipx"] - r["rootx"], abs=1e-12), k
        assert r["njump"] == 0 and r["lcont"] == pytest.approx(r["arc"], abs=2 * DX), k
    for k in ("offx", "offy", "offxy"):
        assert all(last[k][c] == last["on"][c] for c in ("tipx", "tipy", "n", "nbranch")), k


def test_jump_of_more_than_25_mm_stays_one_macro_crack(run, plugin):
    """A crack growing at 1000 m/s reaches a pre-cut crack 32 mm long, 2 spacings ahead, and runs on
    beyond its far end: one jump of about 32 mm, one macro-crack (one branch, the path from the
    seed to the end), and after the jump the tip runs on at the imposed speed (not arrested)."""
    micro = "fix micro all peri/precut segment 10.3 5.5 26.3 5.5 -1 3 units lattice\n"
    s, xend = straight(plugin, {"tip": "seed 0.5 5.5 1 capture 2.5"}, micro=micro, samples=60, nx=48)
    _, wd = run(s)
    t = table(wd, "tip.txt")
    last = t[-1]
    assert last["njump"] == 1
    assert last["jumpmax"] == last["ljump"]
    assert last["ljump"] > 0.025
    assert last["ljump"] == pytest.approx(16 * DX, abs=3 * DX)
    assert last["nbranch"] == 1 and last["nswitch"] == 0     # the same crack before and after
    assert at_cut_end(last["tipx"], xend)
    assert last["arc"] == pytest.approx(last["tipx"] - last["rootx"], abs=1e-12)
    # after the jump: the continuous speed is the imposed one, 1000 m/s, within a spacing per sample
    k = next(i for i, r in enumerate(t) if r["njump"] == 1)
    after = [r["vcont"] for r in t[k + 1:] if r["tipx"] > 27 * DX]
    assert len(after) >= 8
    assert np.mean(after) == pytest.approx(0.5 * DX / (NSTEP * DT), abs=DX / (len(after) * NSTEP * DT))
    assert last["lcont"] + last["ljump"] == pytest.approx(last["arc"] - next(r["arc"] for r in t if r["arc"] > 0),
                                                          abs=1e-12)
