"""The crescent benchmark's variants (pericrack.cases.crescent): the placement rule checked by
independent geometry (sampled distances, not the generator's own), the includes on disk against
their generator, the deck reading a variant (mirror image, bonds cut), and the study's match rule."""
import json
import math
import pathlib

import numpy as np
import pytest

from pericrack.cases import crescent as geo
from pericrack.cases.kw import crescent_include
from pericrack.studies import crescent as study

ROOT = pathlib.Path(__file__).resolve().parents[2]
KW = ROOT / "examples" / "kalthoff-winkler"
NAMES = geo.variant_names()


def sampled(seg, n=101):
    return np.linspace(seg[:2], seg[2:], n)


def polyline_distance(p, path):
    """Least distance of point p to the polyline, by dense sampling of its segments."""
    return min(np.min(np.linalg.norm(sampled(a + b, 401) - p, axis=1)) for a, b in zip(path, path[1:]))


def test_thirty_six_variants_span_the_factors():
    assert len(NAMES) == len(set(NAMES)) == 36
    for factor in (("L2", "L3", "L5"), ("r24", "r40", "r60"), ("tangential", "radial"), ("g3", "g6")):
        for level in factor:
            assert sum(level in n.split("_") for n in NAMES) == 36 // len(factor)
    with pytest.raises(ValueError, match="unknown crescent variant 'L4_r24_radial_g3'"):
        geo.parse("L4_r24_radial_g3")


def test_the_includes_on_disk_are_their_generator():
    for n in NAMES:
        segs, _ = geo.segments(n)
        assert (geo.DIR / f"{n}.in").read_text() == crescent_include(segs, geo.header(n)), n


def test_the_reference_path_reaches_past_the_longest_reach():
    path = geo.read_path()
    assert path[0] == (0.0, 0.0)
    assert max(math.hypot(*p) for p in path) > max(geo.REACHES.values())
    # it runs outwards and down, about 70 deg from the notch axis (-y), as the reference crack does
    x, y = path[-1]
    assert x > 0 and y < 0 and 60 < math.degrees(math.atan2(x, -y)) < 75


@pytest.mark.parametrize("name", NAMES)
def test_placement_rule(name):
    length, reach, direction, gap = geo.parse(name)
    path = geo.read_path()
    segs, dropped = geo.segments(name, path)
    centres = [np.array([(s[0] + s[2]) / 2, (s[1] + s[3]) / 2]) for s in segs]
    radii = np.array([np.hypot(*c) for c in centres])
    arcs = sorted(set(np.round(radii, 9)))
    # arcs 8 mm + k (L + gap) out to the reach, with three cracks each (less any dropped)
    s = length + gap
    expect = [geo.R0 + k * s for k in range(int((reach - geo.R0) / s + 1e-9) + 1)]
    assert np.allclose(arcs, expect, atol=1e-9)
    assert len(segs) + dropped == 3 * len(expect)
    for r in arcs:
        on = [c for c, rr in zip(centres, radii) if abs(rr - r) < 1e-9]
        # one crack of each arc sits on the reference path (the arc's centre) ...
        assert min(polyline_distance(c, path) for c in on) < 2e-5, (name, r)
    for seg, c in zip(segs, centres):
        u = np.subtract(seg[2:], seg[:2])
        assert np.linalg.norm(u) == pytest.approx(length, rel=1e-9)
        cosang = abs(np.dot(u, c)) / (np.linalg.norm(u) * np.linalg.norm(c))
        # ... tangential cracks across the radius, radial ones along it
        assert cosang == pytest.approx(0.0 if direction == "tangential" else 1.0, abs=1e-9)
        # clear of the slot (|x| <= 0.75 mm above the tip) and of the plate's sides, by sampling
        pts = sampled(seg)
        in_slot_band = pts[:, 1] >= 0
        dslot = np.where(in_slot_band, np.abs(np.abs(pts[:, 0]) - geo.SLOT_HALF),
                         np.hypot(np.maximum(np.abs(pts[:, 0]) - geo.SLOT_HALF, 0), pts[:, 1]))
        assert dslot.min() >= geo.CLEAR - 1e-9
        assert not np.any(in_slot_band & (np.abs(pts[:, 0]) <= geo.SLOT_HALF))
        xlo, xhi, ylo, yhi = geo.PLATE
        assert pts[:, 0].min() - xlo >= geo.CLEAR and xhi - pts[:, 0].max() >= geo.CLEAR
        assert pts[:, 1].min() - ylo >= geo.CLEAR and yhi - pts[:, 1].max() >= geo.CLEAR
    # no two cracks closer than the clearance (sampled)
    P = [sampled(g, 61) for g in segs]
    dmin = min(np.min(np.linalg.norm(P[i][:, None] - P[j][None], axis=2))
               for i in range(len(P)) for j in range(i + 1, len(P)))
    assert dmin >= geo.CLEAR - 1e-6


def test_the_deck_cuts_a_variant_at_both_tips_mirrored(plugin, tmp_path):
    import lammps
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR
    name = "L3_r40_radial_g3"
    args = ["-log", "none", "-screen", "none", "-nocite"]
    for k, v in {"dx": 0.004, "out": str(tmp_path), "kwdir": str(KW), "plugin": plugin, "norun": 1,
                 "mc": "crescent", "crescent": name}.items():
        args += ["-var", k, str(v)]
    lmp = lammps.lammps(cmdargs=args)
    lmp.file(str(KW / "kw.in"))
    xn, yt = lmp.extract_variable("xnotch"), lmp.extract_variable("ytip")
    lmp.command("run 0 post no")
    cut = lmp.extract_fix("mc", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 0)
    lmp.close()
    rows = [list(map(float, l.split()[1:5])) for l in (tmp_path / "microcracks.txt").read_text().splitlines()
            if l.startswith("segment")]
    segs, _ = geo.segments(name)
    assert len(rows) == 2 * len(segs)
    # the include writes 7 significant digits: the same cracks to 1e-8 m, in the same order
    right = np.array([[x1 - xn, y1 - yt, x2 - xn, y2 - yt] for x1, y1, x2, y2 in rows if x1 > 0])
    left = np.array([[-x1 - xn, y1 - yt, -x2 - xn, y2 - yt] for x1, y1, x2, y2 in rows if x1 < 0])
    assert np.allclose(right, segs, atol=1e-8, rtol=0) and np.allclose(left, segs, atol=1e-8, rtol=0)
    assert cut > 0


def result(edge, speed):
    """A finished run's metrics in the form pericrack.analysis.results gives them."""
    m = {"pd_initiation_us": 30.45, "pd_edge_us": edge, "pd_avg_speed": speed, "pd_window_speed": speed,
         "pd_angle_deg": 68.0}
    return {"metrics": {"L": m, "R": m}, "microcracks": {"cracks": 2}}


def test_match_rule_is_the_papers_delay_and_speed_change():
    ref = study.row_of("reference", result(91.35, 1264.0), None)
    name = "L5_r40_tangential_g3"
    paper_like = study.row_of(name, result(95.70, 1264.0 * 1188 / 1345), None, ref)
    assert paper_like["match_delay"] and paper_like["match_speed"] and paper_like["match"]
    same_edge = study.row_of(name, result(91.35, 1264.0 * 0.88), None, ref)
    assert not same_edge["match_delay"] and same_edge["match_speed"]
    two_late = study.row_of(name, result(100.05, 1264.0 * 0.88), None, ref)
    assert not two_late["match_delay"]
    slower = study.row_of(name, result(95.70, 1264.0 * 0.80), None, ref)     # -20 %: outside -12 +- 5
    assert slower["match_delay"] and not slower["match_speed"]
    never = study.row_of(name, result(None, None), None, ref)
    assert not never["match"] and study.score(never) == math.inf
    assert study.score(paper_like) < study.score(same_edge) < math.inf


def test_the_page_holds_the_table_the_archived_runs_give():
    # a fresh clone holds the study's runs (studies/crescent: result.json, path.txt, the map's
    # layer); the report made from them is the block on the page, and every variant is in it
    rs = study.rows()
    assert [r["variant"] for r in rs] == ["reference", "arcs"] + NAMES
    text, _ = study.report_table(rs)
    text += study.jittered_table(study.jittered_rows(study.ARCHIVE, study.closest(rs)))
    page = (ROOT / "docs" / "kalthoff-winkler-cases.md").read_text()
    begin = f"<!-- begin: {study.PAGE_BLOCK} (python3 -m pericrack study crescent report) -->\n"
    block = page.split(begin)[1].split(f"<!-- end: {study.PAGE_BLOCK} -->")[0]
    assert block == text
    assert all(r["map"] is not None for r in rs)


def test_a_deck_change_is_checked_run_by_run_and_the_variants_follow(plugin, tmp_path, monkeypatch):
    # each crescent run has its own deck (its pattern's include is part of the hash): a change of
    # the files in common moves every run's hash. check-build reruns reference and arcs (two
    # decks), records each one's mapping, infers the variant's, and the study resumes untouched
    variant = "L3_r40_tangential_g3"
    kw = dict(variants=[variant], dx=0.004, np_=1, echo=[].append)
    study.run(tmp_path, **kw)
    old = {r: json.loads((tmp_path / r / "result.json").read_text())["params"]["deck"]
           for r in ("reference/reference", "arcs/crescent", f"{variant}/crescent")}
    assert len(set(old.values())) == 3
    import hashlib
    from pericrack.cases import kw as kw_cases
    monkeypatch.setattr(kw_cases, "deck_hash",
                        lambda crescent=None, model="pmb": hashlib.sha256(f"new {crescent} {model}".encode()).hexdigest()[:16])
    with pytest.raises(RuntimeError, match="parameters"):
        study.run(tmp_path, **kw)
    logs = []
    assert study.check(tmp_path, np_=1, scratch=tmp_path.parent / (tmp_path.name + "-chk"), echo=logs.append)
    assert any("reference/reference: the same" in l for l in logs) and any("arcs/crescent: the same" in l for l in logs), logs
    new = {r: kw_cases.case_deck("reference" if r.startswith("reference") else "crescent",
                                 json.loads((tmp_path / r / "result.json").read_text())["params"].get("vars"))
           for r in old}
    decks = study.study_builds.load_decks(tmp_path)
    assert decks == {new[r]: old[r] for r in old}
    entries = json.loads((tmp_path / "builds.json").read_text())["same_decks"]
    assert entries[new[f"{variant}/crescent"]]["inferred"] == [f"{variant}/crescent"]
    assert "inferred" not in entries[new["arcs/crescent"]]
    logs2 = []
    study.run(tmp_path, **dict(kw, echo=logs2.append))
    assert all(" 0 to run," in l for l in logs2 if "to run" in l) and any("to run" in l for l in logs2), logs2
