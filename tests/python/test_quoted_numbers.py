"""The front door's numbers have one source each: every number inside a quoted region of README.md
or of a page under docs/ must appear in the generated source that region names.

A quoted region is

    <!-- quote: SOURCE[; SOURCE...] -->
    ... a table or text quoting numbers ...
    <!-- end quote -->

where SOURCE is a file of the repository (a result table, CSV or JSON written by a command) or
`FILE#NAME`, a generated block of FILE:

    <!-- begin: NAME (COMMAND) -->
    ... the output of COMMAND, pasted as it printed it ...
    <!-- end: NAME -->

A quoted number matches a source number equal to it, or one with more decimals that rounds to it
(13.9 quotes 13.87; 1115 quotes 1115.3). Signs are ignored (ranges such as 54-340 are written with
dashes), numbers inside `code spans` and link targets are skipped, and so are numbers glued to
letters (4Jul2026, dx0.001) other than a speed-up's trailing x (13.87x).

Pure Python: needs no LAMMPS and no plugin. The suite's conftest.py stops without a built plugin,
so on a machine without a build run it as

    /usr/bin/python3 -m pytest --noconftest tests/python/test_quoted_numbers.py -q
"""
import math
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

QUOTE = re.compile(r"<!--\s*quote:\s*(.+?)\s*-->(.*?)<!--\s*end quote\s*-->", re.S)
BLOCK = re.compile(r"<!--\s*begin:\s*([\w.-]+)\s*\((.*?)\)\s*-->(.*?)<!--\s*end:\s*\1\s*-->", re.S)
BEGIN = re.compile(r"<!--\s*begin:\s*([\w.-]+)")
END = re.compile(r"<!--\s*end:\s*([\w.-]+)\s*-->")
NUMBER = re.compile(r"(?<![\w.])(\d{1,3}(?:,\d{3})+|\d+(?:\.\d+)?(?:[eE][-+]?\d+)?)(?![A-Za-wyz_\d])")
CODE = re.compile(r"`[^`\n]*`")
LINK_TARGET = re.compile(r"\]\([^)]*\)")
COMMENT = re.compile(r"<!--.*?-->", re.S)

# The reports: each opens with a quoted table of today's numbers, before its first section.
REPORTS = ["validation.md", "accuracy.md", "microcracks.md", "energy.md", "performance.md",
           "reliability.md"]
ISSUE_REF = re.compile(r"\bissues?\s*#?\s*\d+|\b(?:since|before|until|after|in|of|see)\s+#\d+|#\d+\b(?=\))", re.I)


def pages():
    """README.md and every markdown page under docs/ (generated figure tables included: they are
    read by users too)."""
    out = [ROOT / "README.md"]
    out += sorted((ROOT / "docs").rglob("*.md"))
    return [p for p in out if p.exists()]


def numbers(text):
    """The numbers of a text as (value, decimals) pairs, by the rules of the module docstring."""
    text = COMMENT.sub(" ", text)
    text = CODE.sub(" ", text)
    text = LINK_TARGET.sub("]", text)
    found = []
    for m in NUMBER.finditer(text):
        s = m.group(1)
        if re.fullmatch(r"\d{1,3}(?:,\d{3})+", s):
            s = s.replace(",", "")
        mant = s.split("e")[0].split("E")[0]
        decimals = len(mant.split(".")[1]) if "." in mant else 0
        found.append((float(s), decimals, m.group(1)))
    return found


def source_text(spec, page):
    """The text of one SOURCE of a quote: a whole file, or one generated block of it."""
    name = None
    if "#" in spec:
        spec, name = spec.split("#", 1)
    path = ROOT / spec
    assert path.is_file(), f"{page.relative_to(ROOT)}: quoted source {spec} does not exist"
    text = path.read_text(encoding="utf-8", errors="replace")
    if name is None:
        return text
    for m in BLOCK.finditer(text):
        if m.group(1) == name:
            return m.group(3)
    # the markers the study tools write themselves: <!-- BEGIN NAME: command --> ... <!-- END NAME -->
    # (tools/microcrack_study.py) and <!-- NAME --> ... <!-- /NAME --> (tools/stability_study.py)
    for begin, end in ((r"<!--\s*BEGIN " + re.escape(name) + r"\b[^>]*-->", r"<!--\s*END " + re.escape(name) + r"\s*-->"),
                       (r"<!--\s*" + re.escape(name) + r"\s*-->", r"<!--\s*/" + re.escape(name) + r"\s*-->")):
        m = re.search(begin + r"(.*?)" + end, text, re.S)
        if m:
            return m.group(1)
    raise AssertionError(f"{page.relative_to(ROOT)}: {spec} has no generated block '{name}'")


def matches(q, qdec, pool):
    """Whether quoted value q (written with qdec decimals) is one of the source's numbers, equal
    or rounded from one with more decimals; integers of three digits or fewer must be equal."""
    q = abs(q)
    for s, sdec in pool:
        s = abs(s)
        if math.isclose(s, q, rel_tol=1e-12, abs_tol=1e-15):
            return True
        if sdec > qdec and (qdec > 0 or q >= 100):
            if math.isclose(round(s, qdec), q, rel_tol=1e-12, abs_tol=10 ** (-qdec - 3)):
                return True
    return False


def quotes():
    for page in pages():
        text = page.read_text(encoding="utf-8")
        for m in QUOTE.finditer(text):
            yield page, m.group(1), m.group(2), text[:m.start()].count("\n") + 1


def test_every_quoted_number_is_in_its_source():
    missing = []
    count = 0
    for page, specs, body, line in quotes():
        pool = []
        for spec in specs.split(";"):
            pool += [(v, d) for v, d, _ in numbers(source_text(spec.strip(), page))]
        for v, d, raw in numbers(body):
            count += 1
            if not matches(v, d, pool):
                missing.append(f"{page.relative_to(ROOT)}:{line}: {raw} not in {specs}")
    assert count > 0, "no quoted numbers found: the quote markers are gone"
    assert not missing, "quoted numbers not in their sources:\n" + "\n".join(missing)


def test_readme_quotes_its_numbers():
    """README's tables of results come from sources: at least the reference run, the speed-up and
    the timings are quoted regions."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(QUOTE.findall(text)) >= 3
    assert len(text.splitlines()) <= 160, "README is the front page: about 150 lines at most"


@pytest.mark.parametrize("name", REPORTS)
def test_each_report_opens_with_a_quoted_table(name):
    text = (ROOT / "docs" / name).read_text(encoding="utf-8")
    first_section = re.search(r"^## ", text, re.M)
    head = text[:first_section.start()] if first_section else text
    m = QUOTE.search(head)
    if m is None and re.search(r"^Generated by `[^`]+`", head, re.M) and re.search(r"^\|", head, re.M):
        return  # the whole page is the output of the command it names (docs/reliability.md)
    assert m, f"docs/{name}: no quoted table of today's numbers before its first section"
    assert "|" in m.group(2), f"docs/{name}: the opening quote holds no table"


def test_generated_blocks_are_closed_and_name_an_existing_command():
    for page in pages():
        text = page.read_text(encoding="utf-8")
        opened = BEGIN.findall(text)
        closed = END.findall(text)
        assert sorted(opened) == sorted(closed), f"{page.relative_to(ROOT)}: unbalanced blocks"
        names = [m.group(1) for m in BLOCK.finditer(text)]
        assert len(names) == len(set(names)), f"{page.relative_to(ROOT)}: a block name twice"
        for m in BLOCK.finditer(text):
            scripts = re.findall(r"[\w./-]+\.(?:py|sh)\b", m.group(2))
            for s in scripts:
                assert (ROOT / s).is_file(), (
                    f"{page.relative_to(ROOT)}: block {m.group(1)} names {s}, not in the repository")


# Pages exempt from the issue-number check (none: every user page is checked).
NOT_YET_CHECKED_FOR_ISSUES = set()


def test_no_internal_issue_numbers_in_user_pages():
    bad = []
    for page in pages():
        if str(page.relative_to(ROOT)) in NOT_YET_CHECKED_FOR_ISSUES:
            continue
        for i, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
            if ISSUE_REF.search(line):
                bad.append(f"{page.relative_to(ROOT)}:{i}: {line.strip()[:100]}")
    assert not bad, "internal issue numbers in user pages:\n" + "\n".join(bad)


# Pages other engineers are writing in parallel; a link to them is right once they land (none now).
PENDING_PAGES = set()


def test_relative_links_resolve():
    bad = []
    for page in pages() + [ROOT / "CONTRIBUTING.md", ROOT / "CHANGELOG.md"]:
        if not page.exists():
            continue
        text = CODE.sub(" ", page.read_text(encoding="utf-8"))
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue
            path = target.split("#")[0]
            resolved = (page.parent / path).resolve()
            if resolved.is_relative_to(ROOT) and str(resolved.relative_to(ROOT)) in PENDING_PAGES:
                continue
            if not (page.parent / path).exists():
                bad.append(f"{page.relative_to(ROOT)}: {target}")
    assert not bad, "links to nothing:\n" + "\n".join(bad)


def test_the_checker_catches_a_wrong_number(tmp_path):
    """The rules themselves: a number that is not in the source fails, a rounded one passes."""
    pool = [(v, d) for v, d, _ in numbers("| grid | 0.0215 | 13.87x | 1115.3 | 180,873 |")]
    assert matches(13.9, 1, pool) and matches(180873, 0, pool) and matches(1115, 0, pool)
    assert not matches(13.8, 1, pool)
    assert not matches(8.5, 1, pool)
    assert not matches(12, 0, pool)
    assert [raw for _, _, raw in numbers("4Jul2026 dx0.001 `-var dx 0.002` 7.5x")] == ["7.5"]
