"""docs/microcracks.md: its opening text agrees with its verdict table. The verdict table is the
first table of the generated study-table block (pericrack.studies.microcrack verdict_table); the
opening quotes it, and every sentence of the opening's text after it names the rows it rests on,
as `(ROW, ROW: VERDICT)` (groups separated by `;`). Checked: the quoted table is the generated
one, every sentence names a row, every named row exists and has the verdict the sentence states
at one of its margins ("pending" for any "pending (n of N)"), every interval the sentence quotes
is one of its rows' intervals, and every row of the table is named somewhere.

Pure Python: reads the page only."""
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "microcracks.md"
ROW_ID = r"[123]/L\d_R\d\d(?:/[\w.]+)?"
# a verdict may hold its margin in parentheses: "equivalent (+-25 m/s)"
PHRASE = r"(?:[^;()]|\([^()]*\))+"
REF = re.compile(r"\(((?:" + ROW_ID + r"(?:, " + ROW_ID + r")*: " + PHRASE + r")(?:; " + ROW_ID + r"(?:, " + ROW_ID
                 + r")*: " + PHRASE + r")*)\)")
INTERVAL = re.compile(r"[-+]?\d+(?:\.\d+)? \[[-+]?\d+(?:\.\d+)?, [-+]?\d+(?:\.\d+)?\]")


def verdict_table(text):
    """{row id: (effect text, [verdict at each margin])} of the study-table block's first table,
    and its lines."""
    block = text[text.index("<!-- BEGIN study table"):text.index("<!-- END study table -->")]
    lines = []
    for line in block.splitlines()[1:]:
        if not line.startswith("|"):
            break
        lines.append(line)
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    assert head[0] == "row" and head[-2].startswith("verdict") and head[-1].startswith("verdict"), head
    rows = {}
    for line in lines[2:]:
        c = [x.strip() for x in line.strip("|").split("|")]
        rows[c[0]] = (c[3], c[-2:])
    return rows, lines


def opening(text):
    """(the quoted table's lines, the opening's text after it) of the page's first quote."""
    head = text[:re.search(r"^## ", text, re.M).start()]
    m = re.search(r"<!--\s*quote:[^>]*-->(.*?)<!--\s*end quote\s*-->", head, re.S)
    assert m, "the opening quotes no table"
    body = m.group(1).strip("\n").splitlines()
    table = [l for l in body if l.startswith("|")]
    prose = "\n".join(l for l in body if not l.startswith("|"))
    return table, prose


def sentences(prose):
    flat = re.sub(r"\s+", " ", prose.replace("**", "")).strip()
    return [s for s in re.split(r"(?<=[.!?])\s+(?=[A-Z(\"])", flat) if s]


def _norm(verdict):
    return "pending" if verdict.startswith("pending") else verdict


def disagreements(text):
    """What in the page's opening does not agree with its verdict table (empty: all agree)."""
    rows, lines = verdict_table(text)
    table, prose = opening(text)
    bad = []
    if table != lines:
        bad.append("the opening's table is not the generated verdict table (paste it again)")
    named = set()
    for s in sentences(prose):
        refs = REF.findall(s)
        if not refs:
            bad.append(f"names no row: {s!r}")
            continue
        ids_here = []
        for group in "; ".join(refs).split("; "):
            ids, phrase = group.split(": ", 1)
            for i in ids.split(", "):
                ids_here.append(i)
                if i not in rows:
                    bad.append(f"no row {i}: {s!r}")
                elif phrase.strip() not in [_norm(v) for v in rows[i][1]]:
                    bad.append(f"{i} is {rows[i][1]}, not {phrase!r}: {s!r}")
        named |= set(ids_here)
        effects = " ".join(rows[i][0] for i in ids_here if i in rows)
        for iv in INTERVAL.findall(REF.sub("", s)):
            if iv not in effects:
                bad.append(f"{iv} is no interval of {', '.join(ids_here)}: {s!r}")
    missing = sorted(set(rows) - named)
    if missing:
        bad.append(f"rows the text does not name: {', '.join(missing)}")
    return bad


def test_the_opening_agrees_with_the_verdict_table():
    text = PAGE.read_text(encoding="utf-8")
    rows, _ = verdict_table(text)
    assert len(rows) >= 20 and all(len(v) == 2 for _, v in rows.values())
    assert disagreements(text) == []


@pytest.mark.parametrize("change, complaint", [
    # a verdict the table does not give
    (("(1/L3_R30, 1/L5_R30: slower by more than 50 m/s;", "(1/L3_R30, 1/L5_R30: equivalent (+-50 m/s);"), "not"),
    # a sentence that names no row
    (("exceed 25 m/s (1/L3_R15: slower).", "exceed 25 m/s."), "names no row"),
    # an interval that is not the named row's
    (("the slowing, -79 [-158, -1]", "the slowing, -79 [-158, -10]"), "no interval of"),
    # a row that does not exist
    (("(3/L5_R15: not resolved)", "(3/L6_R15: not resolved)"), "no row"),
    # a margin the row's verdict does not name
    (("(1/L2_R30: equivalent (+-50 m/s))", "(1/L2_R30: equivalent (+-25 m/s))"), "not"),
])
def test_the_check_catches_a_text_that_disagrees(change, complaint):
    text = PAGE.read_text(encoding="utf-8")
    old, new = change
    assert old in text, f"the page no longer holds {old!r}: update this test's example"
    bad = disagreements(text.replace(old, new, 1))
    assert any(complaint in b for b in bad), bad


def test_the_check_catches_a_stale_quoted_table():
    text = PAGE.read_text(encoding="utf-8")
    _, lines = verdict_table(text)
    stale = lines[4].replace("pending", "equivalent (+-25 m/s)", 1) if "pending" in lines[4] else lines[4] + " x"
    head = text[:text.index("<!-- BEGIN study table")]
    tail = text[text.index("<!-- BEGIN study table"):]
    bad = disagreements(head.replace(lines[4], stale, 1) + tail)
    assert any("not the generated verdict table" in b for b in bad), bad
