"""pericrack.studies.microcrack on a tiny plan at 4 mm: the cells' deck variables reach the deck,
the jittered references differ, a finished study is not rerun, the report holds every
configuration with its interval."""
import json
import pathlib

import numpy as np
import pytest

from pericrack.studies import microcrack as ms

DX = 0.004
PLAN = [("T3", {"mclen": 0.003, "zscale": 1, "mcgap": 0.001}, ["area_A1"])]


def test_design_is_the_issue_s():
    c = {name: (v, cfgs) for name, v, cfgs in ms.cells(0.001)}
    assert sorted(c) == sorted([f"{l}_{z}" for l in ("L2", "L3", "L5") for z in ("R15", "R30")] +
                               ["orient_aligned", "orient_perpendicular"])
    assert c["L5_R30"][0] == {"mclen": 0.005, "zscale": 2, "mcgap": 0.0025}
    assert len(c["L2_R15"][1]) == 5 and c["orient_aligned"][0]["mcorient"] == "aligned"
    # the least gap exceeds compute crack/tip's default link (1.5 dx)
    assert ms.gap(0.001) > 1.5 * 0.001
    v = ms.jitters(10)
    assert len(set(v)) == 10 and max(abs(x / 32.0 - 1.0) for x in v) <= 0.005


def test_a_simulation_two_cells_hold_runs_once():
    # A1 in the doubled zone (20 mm) is A2 in the plain one (20 mm), both at n0: the same deck
    # input seed for seed (their micro-crack files and tips were byte-identical at 1 mm), so the
    # doubled zone's A1 reads the plain zone's A2 runs, and nothing else is shared
    plan = ms.cells(0.001)
    shared = {(c, k): ms.owner(c, k, plan, 0.001) for c, _, cfgs in plan for k in cfgs}
    moved = {ck: (o[0], o[2]) for ck, o in shared.items() if (o[0], o[2]) != ck}
    assert moved == {(f"{l}_R30", "area_A1"): (f"{l}_R15", "area_A2") for l in ("L2", "L3", "L5")}
    # with only the doubled zone selected, the runs still go to their owner's folder
    sel = ms.select(plan, "L3_R30")
    assert ms.owner("L3_R30", "area_A1", sel, 0.001)[:1] == ("L3_R15",)


def test_tiny_study_runs_resumes_and_reports(plugin, tmp_path, monkeypatch):
    logs = []
    kw = dict(seeds=2, dx=DX, np_=1, n_jitter=2, rnd=2, min_seeds=2, nsample=22, plan=PLAN)
    ms.run(tmp_path, echo=logs.append, **kw)
    res = json.loads((tmp_path / "T3" / "area_A1_s1" / "result.json").read_text())
    assert res["status"] == "ok" and res["params"]["vars"]["mclen"] == "0.003"
    segs = [l.split()[1:5] for l in (tmp_path / "T3" / "area_A1_s1" / "microcracks.txt").read_text().splitlines()
            if l.startswith("segment")]
    a = np.array(segs, float)
    assert len(a) == 14 and np.allclose(np.hypot(a[:, 2] - a[:, 0], a[:, 3] - a[:, 1]), 0.003)
    j1 = json.loads((tmp_path / "reference" / "j1" / "reference" / "result.json").read_text())
    j2 = json.loads((tmp_path / "reference" / "j2" / "reference" / "result.json").read_text())
    assert j1["params"]["vars"]["vimp"] != j2["params"]["vars"]["vimp"]
    # the perturbation reaches the run: the impactor ends at another speed
    assert j1["metrics"]["R"]["impactor_vy_end"] != j2["metrics"]["R"]["impactor_vy_end"]
    # resumed: nothing runs again
    logs2 = []
    ms.run(tmp_path, echo=logs2.append, **kw)
    assert not any("done " in l and " in " in l for l in logs2), logs2
    rows = ms.report_rows(tmp_path, seeds=2, dx=DX, n_jitter=2, plan=PLAN)
    assert [r["cell"] for r in rows] == ["reference (jittered)", "T3"]
    # the statistics' unit is the run (both cracks of a run share its impactor): two references
    # of two cracks each are two runs, and too few for an interval or a verdict
    assert rows[0]["n_runs"] == 2 and rows[1]["n_runs"] == 2
    assert rows[0]["runs"] == "2" and sum(rows[0]["outcome_counts"].values()) == 4
    # short of the design's first look: pending, no interval on the mean
    assert rows[1]["v25"] == rows[1]["v50"] == "pending (2 of 20)" and "[" not in rows[1]["window_speed"]
    table = ms.report_table(rows)
    assert "area_A1" in table and "pending (2 of 20)" in table
    # the figures are made from the finished runs alone
    paths = ms.figures(tmp_path, tmp_path / "fig", seeds=2, dx=DX, n_jitter=2, plan=PLAN, rows=rows)
    assert sorted(p.name for p in paths) == ["T3_damage_91.4us.png", "T3_speed.png"]
    assert all(p.stat().st_size > 10000 for p in paths)
    # a fresh clone holds only what the repository keeps of each run (studies/microcracks/.gitignore):
    # the study resumes from it without running anything, and reports and draws the same
    kept = tmp_path.parent / (tmp_path.name + "-kept")
    for f in tmp_path.rglob("*"):
        if f.is_file() and f.name in ms.KEPT and "fig" not in f.parts:
            (kept / f.relative_to(tmp_path)).parent.mkdir(parents=True, exist_ok=True)
            (kept / f.relative_to(tmp_path)).write_bytes(f.read_bytes())
    assert (kept / "T3" / "area_A1_s1" / ms.LAYER).exists() and not list(kept.rglob("*.lammpstrj*"))
    logs3 = []
    ms.run(kept, echo=logs3.append, **kw)
    assert all(" 0 to run," in l for l in logs3 if "to run" in l) and any("to run" in l for l in logs3), logs3
    assert ms.report_rows(kept, seeds=2, dx=DX, n_jitter=2, plan=PLAN) == rows
    paths = ms.figures(kept, kept / "fig", seeds=2, dx=DX, n_jitter=2, plan=PLAN, rows=rows)
    assert sorted(p.name for p in paths) == ["T3_damage_91.4us.png", "T3_speed.png"]
    # the layer is the full map's mid-thickness layer: the same image
    full = np.load(tmp_path / "T3" / "area_A1_s1" / "damage_91.4us.npz")
    layer = np.load(kept / "T3" / "area_A1_s1" / ms.LAYER)
    img_full, ext_full = ms.kw_figures.layer_image(full["x0"], full["damage"])
    img_layer, ext_layer = ms.kw_figures.layer_image(layer["x0"], layer["damage"])
    assert np.array_equal(img_full, img_layer, equal_nan=True) and ext_full == ext_layer
    assert len(np.unique(layer["x0"][:, 2])) == 1 and len(layer["x0"]) < len(full["x0"])

    # a plugin change that keeps every result (here the same library under other recorded
    # sources): the archived runs are another build until check-build has rerun one and found it
    # the same; then the study resumes with the new build and runs nothing
    orig = json.loads((tmp_path / "T3" / "area_A1_s1" / "result.json").read_text())["build"]["plugin_source_sha256"]
    fake = tmp_path.parent / (tmp_path.name + "-plugin")
    fake.mkdir()
    so = fake / "pericrackplugin.so"
    so.write_bytes(pathlib.Path(plugin).read_bytes())
    (fake / "pericrackplugin.so.source").write_text("f" * 64 + "\n")
    monkeypatch.setattr(ms.kw_worker, "PLUGIN", so)
    with pytest.raises(RuntimeError, match="another build"):
        ms.run(tmp_path, echo=logs.append, **kw)
    logs4 = []
    assert ms.check_build(tmp_path, ["T3/area_A1_s1"], np_=1, scratch=tmp_path.parent / "chk", echo=logs4.append)
    assert any("T3/area_A1_s1: the same" in l for l in logs4), logs4
    assert ms.study_builds.load(tmp_path) == {"f" * 64: orig}
    logs5 = []
    ms.run(tmp_path, echo=logs5.append, **kw)
    assert all(" 0 to run," in l for l in logs5 if "to run" in l) and any("to run" in l for l in logs5), logs5
    # a build whose rerun differs from the archive (here: the archived result altered) is not recorded
    (fake / "pericrackplugin.so.source").write_text("e" * 64 + "\n")
    f = tmp_path / "T3" / "area_A1_s1" / "result.json"
    res = json.loads(f.read_text())
    res["metrics"]["R"]["impactor_vy_end"] += 1.0
    f.write_text(json.dumps(res))
    logs6 = []
    assert not ms.check_build(tmp_path, ["T3/area_A1_s1"], np_=1, scratch=tmp_path.parent / "chk2", echo=logs6.append)
    assert any("differs in metrics" in l for l in logs6), logs6
    assert ms.study_builds.load(tmp_path) == {"f" * 64: orig}


def test_the_repository_keeps_what_the_study_needs():
    """studies/microcracks/.gitignore keeps a run's KEPT files and nothing else of it."""
    import subprocess
    root = ms.ARCHIVE.parents[1]
    names = [f"studies/microcracks/L3_R15/density_1.00_s1/{f}" for f in ms.KEPT]
    names.append(f"studies/microcracks/{ms.study_builds.FILE}")
    dropped = [f"studies/microcracks/L3_R15/density_1.00_s1/{f}" for f in
               ("dump.0.lammpstrj", "log.lammps", "tips.txt", "worker.out", "damage_91.4us.npz", "params.json")]
    dropped.append("studies/microcracks/L3_R15/density_1.00_s1.old-20261220-101010/result.json")
    out = subprocess.run(["git", "check-ignore", "--no-index", "--stdin"], cwd=root, capture_output=True,
                         text=True, input="\n".join(names + dropped) + "\n")
    if out.returncode not in (0, 1):
        pytest.skip(f"git check-ignore failed: {out.stderr.strip()}")
    assert sorted(out.stdout.split()) == sorted(dropped)


def test_effect_map_places_each_cell_by_length_and_count(tmp_path):
    rows = [{"cell": "reference (jittered)", "config": "-", "d_speed": None, "d_edge": None, "n_runs": 10}]
    rows += [{"cell": "L3_R30", "config": c, "d_speed": -100.0 * k, "d_edge": 4.35 * k, "n_runs": 10}
             for k, c in enumerate(ms.CONFIGS)]
    assert ms.effect_map(rows[:1], tmp_path / "none.png") is None
    p = ms.effect_map(rows, tmp_path / "map.png")
    assert p.exists() and p.stat().st_size > 10000
    # the configurations go by their count of micro-cracks: A1 fewest, A2 most
    assert sorted(ms.COUNT, key=ms.COUNT.get) == ["area_A1", "density_0.75", "density_1.00", "density_1.25", "area_A2"]


def test_the_table_goes_into_the_page_between_its_markers(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(f"# title\n\n{ms.PAGE_BEGIN}\nold table\n{ms.PAGE_END}\n\ntext after\n")
    ms.write_into_page(page, "| new | table |\n")
    assert page.read_text() == f"# title\n\n{ms.PAGE_BEGIN}\n| new | table |\n{ms.PAGE_END}\n\ntext after\n"
    page.write_text("no markers\n")
    with pytest.raises(ValueError, match="page.md: needs one line"):
        ms.write_into_page(page, "x")


def test_orientation_contrast_compares_the_two_orientations(monkeypatch):
    rng = np.random.default_rng(2)

    def fake(mean):
        return [{"case": f"r{k}", "side": s, "window_speed": float(v), "t_max_us": 60.0, "edge_us": 95.7,
                 "t_end_us": 117.45, "init_us": 30.45}
                for k in range(10) for s, v in zip("LR", rng.normal(mean, 10.0, 2))]
    by_cell = {"orient_aligned": fake(1000.0), "orient_perpendicular": fake(800.0)}
    monkeypatch.setattr(ms, "reference_values", lambda *a: fake(1100.0))
    monkeypatch.setattr(ms, "crack_values", lambda folder, names: by_cell[pathlib.Path(folder).name])
    plan = ms.select(ms.cells(0.001), "orient_aligned,orient_perpendicular")
    rows = ms.report_rows("/nowhere", seeds=10, plan=plan)
    assert [r["cell"] for r in rows] == ["reference (jittered)", "orient_aligned", "orient_perpendicular",
                                         "orient_perpendicular against orient_aligned"]
    assert rows[-1]["d_speed"] == pytest.approx(-200.0, abs=15.0)
    assert rows[-1]["v50"] == "slower by more than 50 m/s" and rows[-1]["design"]["n"] == 10
    assert rows[1]["d_speed"] == pytest.approx(-100.0, abs=15.0)
    # with the random 5 mm cell of the same zone in the plan, each orientation is also set
    # against the same micro-cracks randomly oriented (length told apart from orientation)
    by_cell["L5_R15"] = fake(950.0)
    rows = ms.report_rows("/nowhere", seeds=10,
                          plan=ms.select(ms.cells(0.001), "L5_R15,orient_aligned,orient_perpendicular"))
    extra = {r["cell"]: r for r in rows if "(random)" in r["cell"]}
    assert sorted(extra) == ["orient_aligned against L5_R15 (random)", "orient_perpendicular against L5_R15 (random)"]
    assert extra["orient_aligned against L5_R15 (random)"]["d_speed"] == pytest.approx(50.0, abs=15.0)
    assert extra["orient_perpendicular against L5_R15 (random)"]["d_speed"] == pytest.approx(-150.0, abs=15.0)
    assert extra["orient_perpendicular against L5_R15 (random)"]["v50"] == "slower by more than 50 m/s"
    # another length's random cell is not the counterpart
    assert ms.random_counterpart(ms.select(ms.cells(0.001), "L3_R15,orient_aligned"), "orient_aligned") is None


def _runs(speeds, jumps=None):
    """Crack values of runs of two cracks each, seeds in order."""
    jumps = jumps or {}
    return [{"case": f"r{k // 2}", "side": "LR"[k % 2], "window_speed": None if v is None else float(v),
             "t_max_us": None if v is None else 55.0, "edge_us": 91.35, "t_end_us": 117.45, "init_us": 30.45,
             "late_jump_mm": jumps.get(k, 0.0)} for k, v in enumerate(speeds)]


def test_a_shielded_tip_is_told_apart_from_a_slower_crack():
    """Two configurations of 20 runs with the same mean slowing (about -50 m/s against a
    reference at 1100 +- 10 m/s): in one, 2 cracks of 40 are shielded (100 m/s) and the others run
    as the reference; in the other, every crack runs 50 m/s slower. The mean cannot tell them
    apart (or calls the first not resolved); the running cracks' column can: equivalent in the
    first, slower in the second."""
    rng = np.random.default_rng(5)
    ref = _runs(rng.normal(1100.0, 10.0, 20))
    shielded = _runs(np.r_[100.0, rng.normal(1100.0, 10.0, 20), 100.0, rng.normal(1100.0, 10.0, 18)])
    slower = _runs(rng.normal(1050.0, 10.0, 40))
    a, b = ms.row("c", "shielded", shielded, ref), ms.row("c", "slower", slower, ref)
    assert a["d_speed"] == pytest.approx(b["d_speed"], abs=10.0) == pytest.approx(-50.0, abs=10.0)
    assert a["outcome_counts"]["arrested"] == 2 and b["outcome_counts"]["running"] == 40
    assert a["not_running"].startswith("2/40 [") and b["not_running"].startswith("0/40 [")
    # the mean: the shielded configuration is not resolved (its two slow runs widen the interval),
    # the other slower, already at the design's first look
    assert a["v25"] == "not resolved" and a["design"]["n"] == 20
    assert b["v25"] == "slower by more than 25 m/s" and b["design"]["n"] == 10
    assert a["running"].endswith("equivalent (+-25 m/s)"), a["running"]
    assert b["running"].endswith("slower by more than 25 m/s") and -60 < float(b["running"].split()[0]) < -40


def test_every_crack_is_counted():
    """A crack without a speed counts in the mean at 0 m/s (it is not dropped) and as its own
    outcome; a slow crack later joined by a long jump is jump-joined, not arrested."""
    rng = np.random.default_rng(6)
    ref = _runs(rng.normal(1100.0, 10.0, 20))
    speeds = list(rng.normal(1100.0, 10.0, 20))
    speeds[3], speeds[8], speeds[11] = None, 80.0, 90.0
    vals = _runs(speeds, jumps={8: 52.0, 11: 3.6})
    r = ms.row("c", "k", vals, ref)
    assert r["outcome_counts"] == {"running": 17, "arrested": 1, "jump_joined": 1, "no_speed": 1}
    assert r["outcomes"] == "17 / 1 / 1 / 1" and r["not_running"].startswith("3/20 [")
    # the mean over all 20 cracks, the missing one at 0 m/s: lower than the mean of the 19 with a speed
    known = [v for v in speeds if v is not None]
    assert float(r["window_speed"].split()[0]) == pytest.approx(sum(known) / 20, abs=0.5)
    assert r["d_speed"] == pytest.approx(sum(known) / 20 - np.mean(ms.run_speeds(ref)), abs=1e-6)
    # the run of the missing crack has the mean of its two cracks, one of them 0
    assert ms.run_speeds(vals)[1] == pytest.approx(speeds[2] / 2)
    assert ms.run_speeds(vals, missing=None)[1] == pytest.approx(speeds[2])


def test_the_plan_counts_the_seeds_each_configuration_still_needs(monkeypatch):
    """Under the design: a configuration at 10 seeds that no look stops needs seeds 11-15 next and
    11-20 at most; one that stopped needs none."""
    rng = np.random.default_rng(8)
    ref = _runs(rng.normal(1100.0, 10.0, 20))
    by = {"L5_R15": lambda n: _runs(rng.normal(700.0, 30.0, 2 * n)),
          "L2_R15": lambda n: _runs(rng.normal(1100.0, 200.0, 2 * n))}
    monkeypatch.setattr(ms, "reference_values", lambda *a: ref)

    def fake(results, cell, cfg, seeds, plan, dx):
        vals = by[cell](10)
        return [dict(v, case=f"{cfg}_s{int(v['case'][1:]) + 1}") for v in vals]
    monkeypatch.setattr(ms, "cell_values", fake)
    plan = ms.select(ms.cells(0.001), "L2_R15,L5_R15")
    needed = ms.still_needed("/nowhere", plan=plan)
    need = {(c, k): (state, a, b) for c, k, n, state, a, b in needed}
    assert len(need) == 10
    state, nxt, most = need["L2_R15", "density_1.00"]
    assert state == "pending (10 of 20)" and nxt == list(range(11, 16)) and most == list(range(11, 21))
    assert need["L5_R15", "density_1.00"] == ("stopped at 10 seeds", [], [])
    pending = sum(x[0].startswith("pending") for x in need.values())
    assert pending >= 5 and all(x == ("stopped at 10 seeds", [], []) for k, x in need.items() if k[0] == "L5_R15")
    assert ms.plan_table(needed)[-1].startswith(
        f"{pending} of 10 configurations pending: {5 * pending} runs to their next look, {10 * pending} at most")


def test_run_stops_a_configuration_only_where_the_design_does():
    """`run` asks decided() after every round of 5 seeds: a configuration far slower than the
    references stops at the design's first look (10 seeds) and stays stopped; one like the
    references runs on, at its look and between looks."""
    rng = np.random.default_rng(9)
    ref = _runs(rng.normal(1100.0, 10.0, 20))
    slow = _runs(rng.normal(700.0, 40.0, 24))        # 12 runs
    same = _runs(rng.normal(1100.0, 150.0, 24))
    assert not ms.decided(slow[:10], ref, 10)        # 5 runs: before the first look
    assert ms.decided(slow[:20], ref, 10) and ms.decided(slow, ref, 10)
    assert not ms.decided(same[:20], ref, 10) and not ms.decided(same, ref, 10)


def test_a_deck_change_that_moves_no_result_is_recorded_and_the_study_resumes(plugin, tmp_path, monkeypatch):
    # a change of the deck's files (kw.in, its includes) changes the deck hash every run records:
    # the archived runs no longer match until check-build has rerun one and found it the same;
    # then the study resumes under the earlier hash and runs nothing
    kw = dict(seeds=1, dx=DX, np_=1, n_jitter=1, rnd=1, min_seeds=1, nsample=12, plan=PLAN)
    ms.run(tmp_path, echo=[].append, **kw)
    old = json.loads((tmp_path / "T3" / "area_A1_s1" / "result.json").read_text())["params"]["deck"]
    assert old == ms.kw_cases.deck_hash()
    monkeypatch.setattr(ms.kw_cases, "deck_hash", lambda crescent=None, model="pmb": "d" * 16)
    with pytest.raises(RuntimeError, match="parameters"):
        ms.run(tmp_path, echo=[].append, **kw)
    logs = []
    assert ms.check_build(tmp_path, ["T3/area_A1_s1"], np_=1, scratch=tmp_path.parent / (tmp_path.name + "-chk"), echo=logs.append)
    assert any("T3/area_A1_s1: the same" in l for l in logs) and any("the deck dddd" in l for l in logs), logs
    assert ms.study_builds.load_decks(tmp_path) == {"d" * 16: old} and ms.study_builds.load(tmp_path) == {}
    logs2 = []
    ms.run(tmp_path, echo=logs2.append, **kw)
    assert all(" 0 to run," in l for l in logs2 if "to run" in l) and any("to run" in l for l in logs2), logs2
    # a second check finds nothing to do
    logs3 = []
    assert ms.check_build(tmp_path, ["T3/area_A1_s1"], np_=1, echo=logs3.append)
    assert any("nothing to check" in l for l in logs3), logs3
    # a deck change that moves a result is not recorded
    monkeypatch.setattr(ms.kw_cases, "deck_hash", lambda crescent=None, model="pmb": "c" * 16)
    f = tmp_path / "T3" / "area_A1_s1" / "result.json"
    res = json.loads(f.read_text())
    res["metrics"]["R"]["impactor_vy_end"] += 1.0
    f.write_text(json.dumps(res))
    assert not ms.check_build(tmp_path, ["T3/area_A1_s1"], np_=1, scratch=tmp_path.parent / (tmp_path.name + "-chk2"), echo=[].append)
    assert "c" * 16 not in ms.study_builds.load_decks(tmp_path)


def test_reference_anatomy_tells_a_jump_in_the_window_from_a_slower_crack(tmp_path):
    """Two references whose tips advance alike at 1100 m/s; in the second, 2.44 mm of the advance at
    60.9 us is a coalescence jump. The study's window speed (continuous length) of the second is
    lower, the slope of continuous plus jump length is the same for both, as is the arc length."""
    t = np.arange(0, 136) * 0.87e-6
    total = np.clip(1100.0 * (t - 20e-6), 0.0, None)
    for k, jump in ((1, 0.0), (2, 0.00244)):
        lj = np.where(t >= 60.9e-6 - 1e-12, jump, 0.0)
        cols = [total, np.zeros_like(t), np.zeros_like(t), total - lj, lj, (lj > 0) * 1.0, np.zeros_like(t),
                np.zeros_like(t)]
        d = tmp_path / "reference" / f"j{k}" / "reference"
        d.mkdir(parents=True)
        head = "TimeStep v_t " + " ".join(f"c_tip{s}[{i}]" for s in "LR" for i in range(10, 18))
        np.savetxt(d / "path.txt", np.column_stack([np.arange(len(t)) * 10, t] + cols + cols),
                   header="Time-averaged data for fix paths\n" + head)
        (d / "result.json").write_text("{}")
    a, b = ms.reference_anatomy(tmp_path, 2, 0.001)
    assert a["window_speed"] == pytest.approx(1100.0, rel=1e-9) and a["jumps"] == []
    assert b["window_speed"] < 1100.0 - 40.0
    assert b["with_jumps"] == pytest.approx(1100.0, rel=1e-9) and b["jumps"] == [pytest.approx((60.9, 2.44))]
    assert a["arc_mm"] == b["arc_mm"]


def test_a_contrast_of_two_finished_arms_is_tested_at_all_their_runs():
    """The orientation contrast sets two arms the design has stopped (10 and 15 seeds) against
    each other: not 'pending' for a look neither will reach, but a fixed-sample test of all their
    runs at 95 %, as the running cracks' speed beside it."""
    rng = np.random.default_rng(3)
    across, along = _runs(rng.normal(800.0, 40.0, 20)), _runs(rng.normal(950.0, 40.0, 30))
    r = ms.row("orient_perpendicular against orient_aligned", "density_1.00", across, along, fixed=True)
    assert r["design"]["n"] == 10 and not r["design"]["pending"] and r["design"]["level"] == pytest.approx(0.95)
    assert r["v25"] == "slower by more than 25 m/s" and "(95.0 %, 10 runs)" in r["diff"]
    assert "pending" not in r["running"] and "(95.0 %, 10 runs)" in r["running"]
