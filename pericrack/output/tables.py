"""The one table writer: markdown tables, CSV files, and a marked section of a doc page.

  markdown(header, rows)                 the lines of a markdown table (cells as str())
  write_csv(path, keys, rows)            rows (dicts) as CSV, None as an empty cell
  replace_section(page, begin, end, text)  the text between a page's two marker lines"""
import csv
import pathlib


def markdown(header, rows):
    """The lines of a markdown table: a header row, the separator, one line per row."""
    return (["| " + " | ".join(map(str, header)) + " |", "|" + "---|" * len(header)]
            + ["| " + " | ".join(map(str, r)) + " |" for r in rows])


def write_csv(path, keys, rows):
    """Rows (dicts holding at least keys; others ignored) as CSV with the header keys; None is an
    empty cell. Returns the path."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r[k]) for k in keys})
    return path


def replace_section(page, begin, end, text):
    """Replace the text between the page's marker lines begin and end with text; ValueError
    naming the page when it lacks them (one begin, then one end)."""
    page = pathlib.Path(page)
    s = page.read_text()
    if s.count(begin) != 1 or s.count(end) != 1 or s.index(begin) > s.index(end):
        raise ValueError(f"{page}: needs one line {begin!r} and, after it, one {end!r}")
    head, rest = s.split(begin)
    _, tail = rest.split(end)
    page.write_text(head + begin + "\n" + text + end + tail)


def publish(text, page, begin, end, fail):
    """Print a report's text and, with a page, write it there between the markers begin and end;
    fail(message) (an argparse parser's error) when the page cannot take it."""
    print(text)
    if page:
        try:
            replace_section(page, begin, end, text)
        except (OSError, ValueError) as e:
            fail(f"--page: {e}")
