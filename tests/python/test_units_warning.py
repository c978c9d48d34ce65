"""A plugin style whose lengths or velocities are in lattice units only because `units` was left
out, in a deck of physical units (here SI): rank 0 warns once, naming the style, the keywords and
`units box`; `units box` and an explicit `units lattice` run silently."""
import pytest

from conftest import warnings_of
from peri_setup import block

DX = 0.002
# each style with lattice-unit values (in the 6 x 6 x 4 block) and the same in box units
STYLES = {
    "Fix peri/precut": ("fix cut all peri/precut segment 1 1 4 4 -1 4",
                        f"fix cut all peri/precut segment {DX} {DX} {4 * DX} {4 * DX} {-DX} {4 * DX}",
                        ["segment"]),
    "Fix peri/impactor": ("fix imp all peri/impactor cylinder axis x center -12 2.5 1.5 radius 2 length 10 "
                          "mass 1 velocity 10 0 0",
                          f"fix imp all peri/impactor cylinder axis x center {-12 * DX} {2.5 * DX} {1.5 * DX} "
                          f"radius {2 * DX} length {10 * DX} mass 1 velocity 10 0 0",
                          ["center", "radius", "length", "velocity"]),
    "Compute crack/tip": ("compute tip all crack/tip seed 1 2 1 capture 2",
                          f"compute tip all crack/tip seed {DX} {2 * DX} {DX} capture {2 * DX}",
                          ["seed", "capture"]),
}


def units_warnings(log):
    return [w for w in warnings_of(log) if "lattice units" in w]


@pytest.mark.parametrize("style", list(STYLES))
def test_default_lattice_units_warn_explicit_ones_do_not(run, plugin, style):
    lattice_cmd, box_cmd, keys = STYLES[style]
    deck = block(6, 6, 4, dx=DX, plugin=plugin) + "fix nve all nve\ntimestep 1e-8\n"
    log, _ = run(deck + lattice_cmd + "\nrun 0\n")
    w = units_warnings(log)
    assert len(w) == 1, warnings_of(log)
    assert w[0].startswith(f"WARNING: {style}:") and "units box" in w[0] and "units si" in w[0]
    assert "0.002" in w[0] and all(k in w[0] for k in keys)
    log, _ = run(deck + lattice_cmd + " units lattice\nrun 0\n")
    assert not units_warnings(log), warnings_of(log)
    log, _ = run(deck + box_cmd + " units box\nrun 0\n")
    assert not units_warnings(log), warnings_of(log)


def test_precut_from_a_file_only_does_not_warn(run, plugin):
    """A crack file is in box units whatever `units` is: nothing is scaled, nothing to warn of."""
    deck = block(6, 6, 4, dx=DX, plugin=plugin)
    deck += f'print "segment {DX} {DX} {4 * DX} {4 * DX} {-DX} {4 * DX}" file cracks.txt screen no\n'
    log, _ = run(deck + "fix cut all peri/precut file cracks.txt\nrun 0\n")
    assert not units_warnings(log), warnings_of(log)


def test_two_ranks_warn_once(run, plugin):
    lattice_cmd = STYLES["Fix peri/impactor"][0]
    log, _ = run(block(6, 6, 4, dx=DX, plugin=plugin) + "fix nve all nve\ntimestep 1e-8\n" + lattice_cmd
                 + "\nrun 0\n", nprocs=2)
    assert len(units_warnings(log)) == 1, warnings_of(log)
