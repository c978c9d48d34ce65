"""The one reader of the files the decks write: tips/path series (fix ave/time, fix print, CSV),
particle dumps (plain or gzip-compressed), dump local entries.

  read_text(path)        the text of a file, gunzipped where its name ends in .gz
  read_columns(path)     column names (or None) and the rows of a CSV / fix ave/time / fix print file
  read_ave_time(path)    names and rows of a fix ave/time file, scalar or vector mode
  tips_csv(src, dst)     the deck's tips.txt as CSV with its column names
  dump_files(folder)     {step: path} of a result folder's numbered dumps
  read_dump(path)        the column names, the rows and the time of one dump snapshot
  read_local(path)       the entries of a dump local file (4 columns)"""
import gzip
import pathlib
import re

import numpy as np

# a numbered dump of the decks, plain or gzip-compressed (kw.in -var gzip yes)
DUMP_NAME = re.compile(r"^dump\.(\d+)\.lammpstrj(\.gz)?$")


def read_text(path):
    """The text of a file, gunzipped where its name ends in .gz."""
    path = pathlib.Path(path)
    if path.suffix == ".gz":
        with gzip.open(path, "rt") as fh:
            return fh.read()
    return path.read_text()


def read_columns(path):
    """Column names (or None) and the data rows of a CSV / fix ave/time / fix print file."""
    names, data = None, []
    with open(path) as fh:
        lines = fh.read().splitlines()
    comments = [l for l in lines if l.startswith("#")]
    body = [l for l in lines if l.strip() and not l.startswith("#")]
    if comments and len(comments[-1][1:].split()) > 1:
        names = comments[-1][1:].split()          # fix ave/time: '# TimeStep c_tip[4] ...'
    if body and "," in body[0]:
        rows = [l.split(",") for l in body]
        try:
            [float(v) for v in rows[0]]
        except ValueError:                        # CSV header
            names, rows = [v.strip() for v in rows[0]], rows[1:]
        data = [[float(v) for v in r] for r in rows]
    else:
        data = [[float(v) for v in l.split()] for l in body]
    if not data:
        raise ValueError(f"{path}: no data rows")
    return names, np.array(data, dtype=float)


def read_ave_time(path):
    """Column names and rows of a `fix ave/time` file. Scalar mode: one row per output
    (names from its last '#' line: TimeStep and the values). Vector mode (a '# TimeStep
    Number-of-rows' line, then blocks): the rows of the last block, names from the '# Row ...'
    line."""
    lines = pathlib.Path(path).read_text().splitlines()
    heads = [l[1:].split() for l in lines if l.startswith("#")]
    body = [l.split() for l in lines if l.strip() and not l.startswith("#")]
    if not heads:
        raise ValueError(f"{path}: no '#' line naming the columns (not a fix ave/time file)")
    if len(heads) >= 2 and heads[-2][:2] == ["TimeStep", "Number-of-rows"]:
        names = heads[-1]
        blocks, k = [], 0
        while k < len(body):
            n = int(body[k][1])
            blocks.append(body[k + 1:k + 1 + n])
            k += 1 + n
        body = blocks[-1] if blocks else []
    else:
        names = heads[-1]
    rows = []
    for r in body:
        if len(r) != len(names):
            raise ValueError(f"{path}: a row of {len(r)} values under {len(names)} names")
        rows.append([float(v) for v in r])
    return names, rows


def tips_csv(src, dst):
    """The deck's tips.txt (fix ave/time) as CSV with the deck's column names (TimeStep, v_t,
    c_tipL[1..9], c_tipR[1..9], f_imp[2], f_imp[5], f_imp[8]): pericrack.analysis.metrics reads it
    with --tip tipL / tipR."""
    lines = pathlib.Path(src).read_text().splitlines()
    names = [l for l in lines if l.startswith("#")][-1][1:].split()
    rows = [l.split() for l in lines if l.strip() and not l.startswith("#")]
    with open(dst, "w") as fh:
        fh.write(",".join(names) + "\n")
        for r in rows:
            fh.write(",".join(r) + "\n")


def dump_files(folder):
    """{step: path} of a result folder's numbered dumps (dump.STEP.lammpstrj or .lammpstrj.gz)."""
    out = {}
    for p in pathlib.Path(folder).iterdir():
        m = DUMP_NAME.match(p.name)
        if m:
            out[int(m.group(1))] = p
    return dict(sorted(out.items()))


def read_dump(path):
    text = read_text(path)
    time = float(text.split("ITEM: TIME\n")[1].split()[0]) if "ITEM: TIME" in text else None
    body = text.split("ITEM: ATOMS")[1].splitlines()
    head = body[0].split()
    return head, np.array([l.split() for l in body[1:] if l.strip()], float), time


def read_local(path):
    body = pathlib.Path(path).read_text().split("ITEM: ENTRIES")[1].splitlines()[1:]
    return np.array([l.split() for l in body if l.strip()], float).reshape(-1, 4)
