"""Every dump the Kalthoff-Winkler deck writes loads in ASE (an independent reader) as it is:
ids, types, box, positions, all three velocities, unique columns, physical time in each frame."""
import os
import pathlib
import subprocess

import numpy as np
import pytest

ase_io = pytest.importorskip("ase.io", reason="python3-ase (Debian) is not installed")

ROOT = pathlib.Path(__file__).resolve().parents[2]
KW = ROOT / "examples" / "kalthoff-winkler"


@pytest.mark.parametrize("extra", [[], ["-var", "mc", "random"], ["-var", "notch", "bridged"]],
                         ids=["reference", "micro-cracks", "bridged"])
def test_every_dump_loads_in_ase(plugin, tmp_path, extra):
    out = tmp_path / "out" / "nested"           # the deck makes the folder
    subprocess.run(["lmp", "-in", str(KW / "kw.in"), "-var", "dx", "0.004", "-var", "kwdir", str(KW),
                    "-var", "plugin", plugin, "-var", "out", str(out), *extra, "-log", "none", "-screen", "none"],
                   check=True, timeout=300, env=dict(os.environ, OMP_NUM_THREADS="1"))
    dumps = sorted(out.glob("dump.*.lammpstrj"))
    assert len(dumps) == 5                       # 0, 30.5, 60.9, 91.4 us and the final state
    times = []
    for f in dumps:
        frames = ase_io.read(f, format="lammps-dump-text", index=":")
        assert len(frames) == 1
        a = frames[0]
        assert len(a) == 2600                      # 4 mm plate after the notches
        assert set(a.get_atomic_numbers()) == {1}  # one type
        v = a.get_velocities()
        assert v.shape == (2600, 3)
        pos = a.get_positions()
        assert pos[:, 0].min() > -0.11 and pos[:, 0].max() < 0.11
        text = f.read_text()
        head = text.split("ITEM: ATOMS")[1].splitlines()[0].split()
        assert len(head) == len(set(head)) and "c_dmg" in head and "f_imp[2]" in head
        assert text.startswith("ITEM: UNITS\nsi\nITEM: TIME\n")
        times.append(float(text.splitlines()[3]))
    times.sort()
    assert times[0] == 0.0 and times[-1] == pytest.approx(117.45e-6, rel=1e-9)
    final = ase_io.read(out / "dump.final.lammpstrj", format="lammps-dump-text")
    assert np.abs(final.get_velocities()).max() > 0.1   # moving at the end
    # the impactor's contact force: downwards (-y), on particles of the impacted edge only (at
    # 4 mm the plate runs ahead of the impactor after about 70 us: no contact in the last frames)
    hits = 0
    for f in dumps:
        rows = [l.split() for l in f.read_text().split("ITEM: ATOMS")[1].splitlines()]
        head, data = rows[0], np.array(rows[1:], float)
        fy, y = data[:, head.index("f_imp[2]")], data[:, head.index("y")]
        hit = fy != 0
        assert np.all(fy[hit] < 0) and np.all(y[hit] > 0.09)
        hits += hit.sum()
    assert hits > 0


def test_gzip_dumps_load_in_ase_as_the_plain_ones(plugin, tmp_path):
    """-var gzip yes: the same dumps as .lammpstrj.gz (LAMMPS pipes them through gzip), which ASE
    reads by their name; every frame equal to the plain run's."""
    def deck(out, *extra):
        subprocess.run(["lmp", "-in", str(KW / "kw.in"), "-var", "dx", "0.004", "-var", "kwdir", str(KW),
                        "-var", "plugin", plugin, "-var", "out", str(out), *extra, "-log", str(out) + ".log",
                        "-screen", "none"], check=True, timeout=300, env=dict(os.environ, OMP_NUM_THREADS="1"))
    deck(tmp_path / "plain")
    deck(tmp_path / "gz", "-var", "gzip", "yes")
    plain = sorted(p.name for p in (tmp_path / "plain").glob("dump.*.lammpstrj"))
    gz = sorted(p.name for p in (tmp_path / "gz").glob("dump.*"))
    assert len(plain) == 5 and gz == [n + ".gz" for n in plain]
    for name in plain:
        with open(tmp_path / "gz" / (name + ".gz"), "rb") as fh:
            assert fh.read(2) == b"\x1f\x8b"                 # gzip's magic number: compressed
        a = ase_io.read(tmp_path / "gz" / (name + ".gz"), format="lammps-dump-text", index=":")
        b = ase_io.read(tmp_path / "plain" / name, format="lammps-dump-text", index=":")
        assert len(a) == len(b) == 1 and len(a[0]) == 2600
        np.testing.assert_array_equal(a[0].get_positions(), b[0].get_positions())
        np.testing.assert_array_equal(a[0].get_velocities(), b[0].get_velocities())
        assert (tmp_path / "gz" / (name + ".gz")).stat().st_size < 0.5 * (tmp_path / "plain" / name).stat().st_size
    # a value other than yes or no stops the deck with a message
    bad = subprocess.run(["lmp", "-in", str(KW / "kw.in"), "-var", "dx", "0.004", "-var", "kwdir", str(KW),
                          "-var", "plugin", plugin, "-var", "out", str(tmp_path / "bad"), "-var", "gzip", "maybe",
                          "-log", "none"], capture_output=True, text=True, timeout=300,
                         env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert "gzip must be yes or no, not maybe" in bad.stdout and not list((tmp_path / "bad").glob("dump.*"))
