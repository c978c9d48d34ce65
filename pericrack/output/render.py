"""A 3-D picture of one Kalthoff-Winkler output frame, as OVITO would show it, made from the
files OVITO reads (the damage dump, the crack-path local dumps, the impactor position from
tips.txt): particles with damage above a threshold coloured by damage (viridis), the plate's
outline, the crack paths of compute crack/tip as lines, the impactor's flat face.

    /usr/bin/python3 -m pericrack render RESULT_FOLDER --step 1050 --out picture.png
"""
import argparse
import pathlib

import numpy as np

from ..analysis.files import dump_files, read_columns, read_dump, read_local


def impactor_y(folder, time):
    """The impactor's centre y at the sample nearest the time (tips.txt column f_imp[2])."""
    head, rows = read_columns(pathlib.Path(folder) / "tips.txt")
    k = int(np.argmin(np.abs(rows[:, head.index("v_t")] - time)))
    return rows[k, head.index("f_imp[2]")]


def render(folder, step, out, threshold=0.3):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    folder = pathlib.Path(folder)
    dumps = dump_files(folder)
    if step not in dumps:
        raise SystemExit(f"no dump.{step}.lammpstrj(.gz) in {folder} (steps: {list(dumps)})")
    head, a, time = read_dump(dumps[step])
    x, y, z = (a[:, head.index(k)] * 1e3 for k in "xyz")
    d = a[:, head.index("c_dmg")]
    fig = plt.figure(figsize=(9, 6.5))
    ax = fig.add_subplot(projection="3d")
    m = d > threshold
    sc = ax.scatter(x[m], y[m], z[m], c=d[m], cmap="viridis", vmin=0, vmax=1, s=2, depthshade=False)
    # plate outline (its particle extent) and the notch slots' bottom edges
    xl, xh, yl, yh, zl, zh = x.min(), x.max(), y.min(), y.max(), z.min(), z.max()
    for zz in (zl, zh):
        ax.plot([xl, xh, xh, xl, xl], [yl, yl, yh, yh, yl], [zz] * 5, color="0.5", lw=0.8)
    for xx in (xl, xh):
        for yy in (yl, yh):
            ax.plot([xx, xx], [yy, yy], [zl, zh], color="0.5", lw=0.8)
    for side in "LR":
        f = folder / f"path{side}.{step}.txt"
        if f.exists():
            p = read_local(f) * np.array([1e3, 1e3, 1e3, 1.0])
            if len(p):
                ax.plot(p[:, 0], p[:, 1], np.full(len(p), zh), color="crimson", lw=2, zorder=5)
    # the notch slots (their mid-planes, from the tip to the impacted edge) and the impactor's
    # flat face (radius 25 mm about x = 0) where it crosses the plate, at its current position
    for xn in (-25.5, 25.5):
        ax.plot([xn, xn], [50, yh], [zh, zh], color="0.3", lw=1.5)
    yi = (impactor_y(folder, time) - 0.05) * 1e3 if time is not None else yh
    ax.plot([-25, 25, 25, -25, -25], [yi] * 5, [zl, zl, zh, zh, zl], color="0.2", lw=1.5)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z [mm]", labelpad=-8)
    ax.set_zticks([0, 8])
    ax.set_box_aspect((xh - xl, yh - yl + 5, 30))
    ax.view_init(elev=70, azim=-80)
    fig.colorbar(sc, ax=ax, shrink=0.6, label=f"damage (particles above {threshold})")
    title = f"{folder.name}, t = {time * 1e6:.2f} us" if time is not None else folder.name
    ax.set_title(title + ":\ndamage, crack paths (red), notch slots and impactor face (grey)")
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder", help="a case's result folder (dump.*.lammpstrj or .lammpstrj.gz, path?.*.txt, tips.txt)")
    ap.add_argument("--step", type=int, required=True, help="time step of the dump to draw")
    ap.add_argument("--out", required=True, help="PNG to write")
    ap.add_argument("--threshold", type=float, default=0.3, help="least damage drawn (default 0.3)")
    a = ap.parse_args(argv)
    print(render(a.folder, a.step, a.out, a.threshold))
    return 0
