"""pericrack.studies.tracker: which of the micro-crack study's runs are rerun with the tracker
seeded along the whole notch, where the reruns go, and what the report makes of them."""
import json
import pathlib

import numpy as np

from pericrack.studies import microcrack as ms
from pericrack.studies import tracker

PLAN = [("C", {"mclen": 0.003, "zscale": 1, "mcgap": 0.0025}, ["density_1.00"])]


def _crack(case, side, speed, late=0.0):
    return {"case": case, "side": side, "window_speed": speed, "t_max_us": None, "edge_us": None,
            "t_end_us": 117.45, "init_us": 30.45, "late_jump_mm": late}


def _fake_study(monkeypatch):
    ref = [_crack(f"reference/j{k}", s, 1100.0) for k in (1, 2) for s in "LR"]
    vals = ([_crack("density_1.00_s1", s, 1050.0) for s in "LR"]                     # both run
            + [_crack("density_1.00_s2", "L", None), _crack("density_1.00_s2", "R", 1000.0)]   # no speed
            + [_crack("density_1.00_s3", "L", 90.0, late=40.0), _crack("density_1.00_s3", "R", 1000.0)]
            + [_crack("density_1.00_s4", "L", 90.0, late=3.0), _crack("density_1.00_s4", "R", 1000.0)])
    monkeypatch.setattr(ms, "cells", lambda dx: PLAN)
    monkeypatch.setattr(ms, "reference_values", lambda *a: ref)
    monkeypatch.setattr(ms, "cell_values", lambda results, cell, cfg, seeds, plan, dx: vals[:2 * seeds])
    return ref, vals


def test_the_runs_of_cracks_without_a_speed_or_jump_joined_are_rerun_with_the_notch_seed(monkeypatch, tmp_path):
    _fake_study(monkeypatch)
    # every run with a crack that does not run: no speed, jump-joined (a 40 mm late jump) and
    # arrested (a 3 mm one, below the 10 mm of a joining jump); not the run whose cracks both run
    assert [(c, case) for c, _, case, _, _ in tracker.selected(tmp_path)] == \
        [("C", "density_1.00_s2"), ("C", "density_1.00_s3"), ("C", "density_1.00_s4")]
    calls = []
    monkeypatch.setattr(ms.kw_worker, "run_case_list", lambda cases, *a, **kw: calls.append(cases))
    tracker.run(tmp_path, echo=None)
    assert len(calls) == 1                 # one batch: on a cluster they run side by side
    # and, for the check, the cell's first run whose cracks both run (seed 1)
    assert [c.name for c in calls[0]] == ["C/density_1.00_s2", "C/density_1.00_s3", "C/density_1.00_s4",
                                          "C/density_1.00_s1"]
    for c in calls[0]:
        assert c.folder.parent == (tmp_path / ms.TRACKER_SUB / "C").resolve()
        assert c.params["pair"] == "peri/pmb/fast"
        assert c.params["vars"] == {k: str(v) for k, v in dict(PLAN[0][1], tracker="notch").items()}


def test_the_report_gives_each_selected_crack_its_root_and_notch_seeded_outcome(monkeypatch, tmp_path):
    _fake_study(monkeypatch)
    run = tmp_path / ms.TRACKER_SUB / "C" / "density_1.00_s2"
    run.mkdir(parents=True)
    # root.txt: step, time, left and right root heights [m] every sample; the last row counts
    np.savetxt(run / "root.txt", [[0, 0.0, 0.0, 0.0], [50, 4.35e-6, 0.0087, 0.0]], header="fix roots")
    monkeypatch.setattr(ms, "crack_values", lambda folder, names: [_crack(names[0], "L", 1080.0),
                                                                   _crack(names[0], "R", 1000.0)]
                        if names == ["density_1.00_s2"] else [])
    rows = tracker.rows(tmp_path)
    assert [(r["case"], r["side"], r["tip_outcome"]) for r in rows] == \
        [("density_1.00_s2", "L", "no_speed"), ("density_1.00_s3", "L", "jump_joined"),
         ("density_1.00_s4", "L", "arrested")]
    a, b, _ = rows
    assert a["root_mm"] == 8.7 and a["notch_outcome"] == "running" and a["notch_speed"] == 1080.0
    assert b["notch_outcome"] is None          # not rerun yet: shown as such
    text = tracker.table(rows)
    assert "| C | density_1.00_s2 | L | no speed | - | 8.7 | running | 1080 |" in text
    assert "3 cracks in 3 runs; rerun 1: 1 rooted on a flank" in text and "not run" in text


def test_the_study_cost_leaves_the_reruns_out(tmp_path):
    for d, wall in (("C/density_1.00_s1", 40.0), (f"{ms.TRACKER_SUB}/C/density_1.00_s1", 30.0)):
        (tmp_path / d).mkdir(parents=True)
        (tmp_path / d / "result.json").write_text(json.dumps({"status": "ok", "wall_s": wall}))
    assert ms.study_cost(tmp_path) == (1, 40.0)


def test_the_check_compares_running_cracks_under_both_seeds(monkeypatch, tmp_path):
    _fake_study(monkeypatch)
    assert [(c, case) for c, _, case, _, _ in tracker.check_runs(tmp_path)] == [("C", "density_1.00_s1")]
    assert "not rerun yet" in tracker.check_text(tracker.check_rows(tmp_path))
    monkeypatch.setattr(ms, "crack_values", lambda folder, names: [_crack(names[0], "L", 1050.0),
                                                                   _crack(names[0], "R", 1050.5)])
    text = tracker.check_text(tracker.check_rows(tmp_path))
    assert "2 rerun with the notch seed, window speeds differ by at most 0.5 m/s" in text


def test_the_measurement_takes_the_notch_seeded_values_of_the_cracks_that_do_not_run(monkeypatch, tmp_path):
    _fake_study(monkeypatch)
    monkeypatch.setattr(ms, "crack_values", lambda folder, names: [_crack(names[0], "L", 1100.0),
                                                                   _crack(names[0], "R", 5.0)]
                        if names == ["density_1.00_s2"] and ms.TRACKER_SUB in str(folder) else [])
    run = tmp_path / ms.TRACKER_SUB / "C" / "density_1.00_s2"
    run.mkdir(parents=True)
    np.savetxt(run / "root.txt", [[50, 4.35e-6, 0.0025, 0.0]], header="fix roots")
    vals = ms.cell_values(tmp_path, "C", "density_1.00", 20, PLAN, 0.001)
    mv = ms.measured(tmp_path, "C", vals, 550.0)
    # s2 L (no speed) takes its rerun's 1100 m/s, rooted 2.5 mm up the flank; s2 R runs under the
    # tip seed and keeps 1000 (not the rerun's 5); s3 L and s4 L have no rerun yet: kept, marked
    assert [v["window_speed"] for v in mv] == [1050.0, 1050.0, 1100.0, 1000.0, 90.0, 1000.0, 90.0, 1000.0]
    assert mv[2]["tip_outcome"] == "no_speed" and mv[2]["root_mm"] == 2.5 and not mv[2].get("rerun_missing")
    assert [bool(v.get("rerun_missing")) for v in mv] == [False] * 4 + [True, False, True, False]
    assert ms.from_flank(mv, 550.0) == 1
    # the design decides nothing while a crack waits for its rerun, however clear the rest
    ref = [_crack(f"reference/j{k}", s, 1100.0 + k) for k in range(20) for s in "LR"]
    slow = [_crack(f"k_s{k}", s, 300.0 + k) for k in range(10) for s in "LR"]
    assert ms.decided(slow, ref, 10)
    assert not ms.decided(slow[:-1] + [dict(slow[-1], rerun_missing=True)], ref, 10)
    (r,) = tracker.verdict_rows(tmp_path, plan=PLAN)
    assert (r["replaced"], r["missing"]) == (1, 2) and r["tip"]["pending"] and r["notch"]["pending"]
    assert r["notch"]["diff"] > r["tip"]["diff"]


def test_run_makes_the_notch_seeded_reruns_before_the_design_decides(monkeypatch, tmp_path):
    """`study microcrack run`: before each round's decision (and after the last round) the runs
    holding a crack that does not run are rerun notch-seeded, so the design decides on the
    study's measurement."""
    ref, vals = _fake_study(monkeypatch)
    monkeypatch.setattr(ms, "reference_values", lambda *a: ref)
    batches = []
    monkeypatch.setattr(ms.kw_worker, "run_case_list", lambda cases, *a, **kw: cases and batches.append(
        (ms.TRACKER_SUB in str(cases[0].folder), [c.name for c in cases])))
    monkeypatch.setattr(ms.kw_worker, "build_id", lambda: "b")
    monkeypatch.setattr(ms.kw_cases, "deck_hash", lambda **kw: "d")
    ms.run(tmp_path, seeds=4, rnd=2, n_jitter=0, plan=PLAN, echo=lambda *a: None)
    # the study's rounds (seeds 1-2, 3-4); the reruns: before the second round's decision those of
    # seeds 1-2 (s2: no speed), after the last round those of seeds 1-4 (s2, s3 jump-joined, s4
    # arrested), each batch into the reruns' folder
    assert batches == [(False, ["C/density_1.00_s1", "C/density_1.00_s2"]),
                       (True, ["C/density_1.00_s2"]),
                       (False, ["C/density_1.00_s3", "C/density_1.00_s4"]),
                       (True, ["C/density_1.00_s2", "C/density_1.00_s3", "C/density_1.00_s4"])]


def test_the_speed_figures_draw_a_slow_crack_from_its_notch_seeded_rerun(monkeypatch, tmp_path):
    monkeypatch.setattr(ms, "cells", lambda dx: PLAN)
    monkeypatch.setattr(ms, "measured_values", lambda *a: [
        {"case": "density_1.00_s1", "side": "L", "tip_outcome": "no_speed"},
        {"case": "density_1.00_s1", "side": "R"},
        {"case": "density_1.00_s2", "side": "L", "tip_outcome": "arrested", "rerun_missing": True}])
    monkeypatch.setattr(ms, "crack_paths", lambda d, dx: [(pathlib.Path(d) / s, dx) for s in "LR"])
    got = [p.relative_to(tmp_path).as_posix() for p, _ in ms._runs(tmp_path, "C", "density_1.00", 2, PLAN, 0.001, 550.0)]
    assert got == [f"{ms.TRACKER_SUB}/C/density_1.00_s1/L", "C/density_1.00_s1/R", "C/density_1.00_s2/L"]
