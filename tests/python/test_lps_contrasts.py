"""The LPS contrasts study (pericrack.studies.lps_contrasts): its plan is the micro-crack study's two
decisive configurations with the study's deck variables, and every run it makes (references,
configurations, notch-seeded reruns) carries the LPS model and its pair style."""
import pathlib

from pericrack.studies import lps_contrasts as lc
from pericrack.studies import microcrack as ms


def test_the_plan_is_the_two_contrasts_of_the_study():
    plan = lc.plan()
    assert [(c, cfgs) for c, _, cfgs in plan] == [("L2_R15", ["density_0.75"]), ("L5_R15", ["density_1.00"])]
    full = {c: v for c, v, _ in ms.cells(0.001)}
    for cell, dvars, cfgs in plan:
        assert dvars == full[cell]      # the same micro-cracks as under PMB
        assert ms.owner(cell, cfgs[0], plan, 0.001)[0] == cell    # run in its own cell's folder


def test_every_run_carries_the_lps_model(tmp_path, monkeypatch):
    """run() with the case runner replaced: the references, the round's runs and the reruns of the
    slow cracks all have model lps, nu 0.3 and peri/lps/fast."""
    seen = []
    monkeypatch.setattr(ms.kw_worker, "run_case_list", lambda cases, *a, **k: seen.extend(cases))
    monkeypatch.setattr(ms, "reference_values", lambda *a, **k: [{"window_speed": 1000.0}])
    monkeypatch.setattr(ms, "measured_values", lambda *a, **k: [])
    monkeypatch.setattr(ms, "slow_runs", lambda results, plan, dx, seeds, half: [
        (c, cfgs[0], f"{cfgs[0]}_s1", dvars, {}) for c, dvars, cfgs in plan])
    lc.run(tmp_path, seeds=5, np_=2)
    kinds = {pathlib.Path(c.folder).parent.name for c in seen}
    assert {"j1", "L5_R15", "L2_R15"} <= kinds and any("tracker-notch" in str(c.folder) for c in seen)
    for c in seen:
        assert c.params["pair"] == "peri/lps/fast"
        assert c.params["vars"]["model"] == "lps" and c.params["vars"]["nu"] == "0.3"


def test_check_build_reruns_the_finished_check_runs_only(tmp_path, monkeypatch):
    import pytest
    with pytest.raises(SystemExit, match="no finished run"):
        lc.check_build(tmp_path)
    (tmp_path / "reference" / "j1" / "reference").mkdir(parents=True)
    (tmp_path / "reference" / "j1" / "reference" / "result.json").write_text("{}")
    seen = {}
    monkeypatch.setattr(ms, "check_build", lambda results, runs, np_, echo: seen.setdefault("runs", runs) and True)
    assert lc.check_build(tmp_path)
    assert seen["runs"] == ("reference/j1/reference",)
