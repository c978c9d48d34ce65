"""pericrack.studies.builds: which plugin sources a study's archived runs stand for."""

import pytest

from pericrack.run import sweep
from pericrack.studies import builds as sb

A, B, C = "a" * 64, "b" * 64, "c" * 64


def test_a_recorded_build_is_the_build_its_runs_were_made_with(tmp_path):
    assert sb.load(tmp_path) == {}
    sb.record(tmp_path, B, A, ["reference/j1/reference"], 20260704)
    sb.record(tmp_path, C, B, ["L5_R15/density_1.25_s1"], 20260704)
    same = sb.load(tmp_path)
    assert sb.canonical_sources(C, same) == A and sb.canonical_sources(A, same) == A
    run = {"plugin_sha256": "1" * 64, "plugin_source_sha256": A, "lammps_version": 20260704}
    now = {"plugin_sha256": "2" * 64, "plugin_source_sha256": C, "lammps_version": 20260704}
    # without the record a run of A is another build for C; with it, the same
    assert sweep.build_difference(run, now)
    assert sweep.build_difference(run, sb.canonical_build(now, same)) == ""
    # another host LAMMPS stays another build
    assert sweep.build_difference(run, sb.canonical_build(dict(now, lammps_version=20210929), same))
    # sources never recorded are left alone
    other = dict(now, plugin_source_sha256="d" * 64)
    assert sb.canonical_build(other, same) == other


def test_a_run_made_by_equated_sources_is_finished_on_resume(tmp_path):
    """A run made after check-build equated the current sources C with the archive's A records its
    own build (C). Resumed with C, it is the archive's build, as the runs made by A are: both are
    'done', not 'rebuilt' (the recorded build is canonicalized as the current one is)."""
    import json
    sb.record(tmp_path, C, A, ["reference/j1/reference"], 20260704)
    same = sb.load(tmp_path)
    now = {"plugin_sha256": "2" * 64, "plugin_source_sha256": C, "lammps_version": 20260704}
    params = {"case": "reference"}
    for name, src in (("old", A), ("new", C)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "result.json").write_text(json.dumps(
            {"status": "ok", "params": params, "build": dict(now, plugin_source_sha256=src)}))
    current = sb.canonical_build(now, same)
    canon = sb.recorded_canon(same)
    assert sweep.state_of(tmp_path / "old", params, current, canon) == "done"
    assert sweep.state_of(tmp_path / "new", params, current, canon) == "done"
    # without the canon the run of C compares its own sources with the canonical A: "rebuilt"
    assert sweep.state_of(tmp_path / "new", params, current) == "rebuilt"


def test_a_run_recorded_under_an_equated_deck_is_finished_on_resume(tmp_path):
    """A rerun that recorded the current deck D, which check-build equated with the study's deck
    E: resumed under E it is finished, not a run with other parameters; a deck not equated is."""
    import json
    same_decks = {"d" * 16: "e" * 16}
    for name, deck in (("equated", "d" * 16), ("other", "f" * 16)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "result.json").write_text(json.dumps(
            {"status": "ok", "params": {"case": "reference", "deck": deck}}))
    params = {"case": "reference", "deck": "e" * 16}
    canon = sb.recorded_deck_canon(same_decks)
    assert sweep.state_of(tmp_path / "equated", params, canon_params=canon) == "done"
    assert sweep.state_of(tmp_path / "equated", params) == "mismatch"
    assert sweep.state_of(tmp_path / "other", params, canon_params=canon) == "mismatch"


def test_a_cycle_or_a_broken_file_is_an_error(tmp_path):
    with pytest.raises(RuntimeError, match="cycle"):
        sb.canonical_sources(A, {A: B, B: A})
    (tmp_path / sb.FILE).write_text("{\"something\": 1}")
    with pytest.raises(RuntimeError, match="not a builds file"):
        sb.load(tmp_path)


def test_only_run_time_memory_and_the_build_may_differ():
    a = {"status": "ok", "wall_s": 40.0, "peak_rss_mb_total": 600.0, "build": {"x": 1},
         "series": {"t": [1.0, 2.0]}, "metrics": {"R": {"edge_us": 91.35}}}
    b = dict(a, wall_s=55.0, peak_rss_mb_total=610.0, build={"x": 2})
    assert sb.result_difference(a, b) == []
    c = dict(b, series={"t": [1.0, 2.0000000001]})
    assert sb.result_difference(a, c) == ["series"]
    assert sb.result_difference(a, dict(a, natoms=5)) == ["natoms"]


def test_decks_are_recorded_apart_from_the_sources(tmp_path):
    d1, d2, d3 = "1" * 16, "2" * 16, "3" * 16
    sb.record(tmp_path, d2, d1, ["reference/j1/reference"], 20260704, key=sb.DECKS)
    assert sb.load(tmp_path) == {} and sb.load_decks(tmp_path) == {d2: d1}
    sb.record(tmp_path, B, A, ["reference/j1/reference"], 20260704)
    sb.record(tmp_path, d3, d2, ["reference/j1/reference"], 20260704, key=sb.DECKS)
    assert sb.load(tmp_path) == {B: A}
    same = sb.load_decks(tmp_path)
    assert sb.canonical_deck(d3, same) == d1 and sb.canonical_deck("4" * 16, same) == "4" * 16
    with pytest.raises(RuntimeError, match="cycle"):
        sb.canonical_deck(d1, {d1: d2, d2: d1})
