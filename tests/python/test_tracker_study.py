"""pericrack.studies.tracker: which of the micro-crack study's runs are rerun with the tracker
seeded along the whole notch, where the reruns go, and what the report makes of them."""
import json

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
    monkeypatch.setattr(ms, "owned_values", lambda results, plan, dx, seeds=20: iter([("C", "density_1.00", vals)]))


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


def test_the_corrected_values_replace_only_the_cracks_that_do_not_run(monkeypatch, tmp_path):
    _fake_study(monkeypatch)
    monkeypatch.setattr(ms, "crack_values", lambda folder, names: [_crack(names[0], "L", 1100.0),
                                                                   _crack(names[0], "R", 5.0)]
                        if names == ["density_1.00_s2"] else [])
    vals = next(iter(ms.owned_values(tmp_path, PLAN, 0.001)))[2]
    cv, done, missing = tracker.corrected(tmp_path, "C", vals, 550.0)
    # s2 L (no speed) takes its rerun's 1100 m/s; s2 R runs under the tip seed and keeps 1000;
    # s3 L and s4 L have no rerun yet and keep theirs
    assert (done, missing) == (1, 2)
    assert [v["window_speed"] for v in cv] == [1050.0, 1050.0, 1100.0, 1000.0, 90.0, 1000.0, 90.0, 1000.0]
    (r,) = tracker.verdict_rows(tmp_path, plan=PLAN)
    assert r["replaced"] == 1 and r["tip"]["pending"] and r["notch"]["pending"]
    assert r["notch"]["diff"] > r["tip"]["diff"]
