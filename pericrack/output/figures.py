"""Figures of the Kalthoff-Winkler study as a paper prints them (pericrack.cli report
makes them from a results folder; these functions take plain inputs).

  damage_maps     damage at 91.4 us of one seed per case: the mid-thickness layer of particles,
                  axes in mm, damage 0-1 on a perceptual colour map (viridis) with a colour bar
  speed_series    crack speed against time in the paper's window 52.2-91.4 us, one panel per
                  series (the density series as the paper's Fig. 9, the zone-area series as its
                  Fig. 12): the continuous speed of the crack path (pericrack.analysis.speed
                  continuous_speed: least-squares slope over 5 spacings of advance), median and
                  inter-quartile band over the seeds and both cracks of each case; the initial
                  speed (the median's first sample in the window, circle) and the maximum (the
                  median's largest value in the window, triangle) marked and given in the legend
  layouts         micro-crack layouts as the paper's Figs. 7 and 10: the micro-crack rectangles
                  (seen along z: segments) of one seed per case about both notch tips, the notch
                  slots and the zone circles, from the case's micro-crack file (fix peri/precut
                  `write`: microcracks.txt)."""
import math
import pathlib
import warnings

import numpy as np

from . import vtk as cracks_vtk
from ..analysis import speed as crack_speed

WINDOW = crack_speed.WINDOW
ZONE_RADIUS = {"A1": 0.010, "A0": 0.015, "A2": 0.020}
CMAP = "viridis"
# a case's shade of the colour map, the same in every panel (n0 = A0: one simulation)
SERIES_SHADE = {"0.75 n0": 0.8, "n0": 0.45, "A0": 0.45, "1.25 n0": 0.1, "A1": 0.8, "A2": 0.1, "crescent": 0.6}


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def mid_layer(x0):
    """Which particles of a lattice (reference positions x0) lie in its mid-thickness layer."""
    x0 = np.asarray(x0, float)
    zs = np.unique(np.round(x0[:, 2], 9))
    return np.isclose(x0[:, 2], zs[len(zs) // 2])


def layer_image(x0, values):
    """The mid-thickness layer of a lattice as an image: (image, extent in mm); NaN where the
    lattice has no particle (the notch slots)."""
    x0 = np.asarray(x0, float)
    layer = mid_layer(x0)
    xs, ys = x0[layer, 0], x0[layer, 1]
    h = np.min(np.diff(np.unique(np.round(xs, 9))))
    ix = np.rint((xs - xs.min()) / h).astype(int)
    iy = np.rint((ys - ys.min()) / h).astype(int)
    img = np.full((iy.max() + 1, ix.max() + 1), np.nan)
    img[iy, ix] = np.asarray(values, float)[layer]
    ext = [(xs.min() - h / 2) * 1e3, (xs.max() + h / 2) * 1e3, (ys.min() - h / 2) * 1e3, (ys.max() + h / 2) * 1e3]
    return img, ext


def damage_maps(panels, out, time_us=91.35, key="damage"):
    """panels: [(title, npz file with x0 and damage)]; one image per panel, a shared colour bar."""
    plt = _plt()
    import matplotlib as mpl
    n = len(panels)
    ncol = min(n, 3)
    nrow = (n + ncol - 1) // ncol
    fig, axs = plt.subplots(nrow, ncol, figsize=(3.6 * ncol + 0.9, 2.1 * nrow + 0.5), squeeze=False,
                            sharex=True, sharey=True, constrained_layout=True)
    cmap = mpl.colormaps[CMAP].copy()
    cmap.set_bad("white")
    im = None
    for ax, (title, f) in zip(axs.flat, panels):
        d = np.load(f)
        img, ext = layer_image(d["x0"], d[key])
        im = ax.imshow(img, origin="lower", cmap=cmap, vmin=0.0, vmax=1.0, interpolation="nearest", extent=ext)
        ax.set_title(title, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.set_aspect("equal")
    for ax in axs.flat[n:]:
        ax.axis("off")
    for ax in axs[-1]:
        ax.set_xlabel("x [mm]", fontsize=8)
    for ax in axs[:, 0]:
        ax.set_ylabel("y [mm]", fontsize=8)
    cb = fig.colorbar(im, ax=axs, shrink=0.9, pad=0.01)
    cb.set_label(f"damage at {time_us:g} us (mid-thickness layer)", fontsize=8)
    cb.ax.tick_params(labelsize=7)
    fig.savefig(out, dpi=200)
    plt.close(fig)
    return out


def speed_band(runs, window=WINDOW):
    """Time [s] in the window, median, 25 and 75 % of the continuous speed over runs (each
    (crack_speed.load_path series, dx)), per sample; the runs share their sample times (the
    shortest run sets how many)."""
    n = min(len(r[0]["t"]) for r in runs)
    t = np.asarray(runs[0][0]["t"][:n], float)
    S = []
    for series, dx in runs:
        sp, _ = crack_speed.continuous_speed(series["t"][:n], series["lcont"][:n], dx, advance=5 * dx)
        S.append([np.nan if v is None else v for v in sp])
    S = np.array(S, float)
    inw = (t >= window[0] - 1e-12) & (t <= window[1] + 1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        med = np.nanmedian(S[:, inw], 0)
        q25 = np.nanpercentile(S[:, inw], 25, 0)
        q75 = np.nanpercentile(S[:, inw], 75, 0)
    return t[inw], med, q25, q75


def initial_and_max(t, med):
    """(t, v) of the median's first defined sample and of its largest value, or None each."""
    ok = np.flatnonzero(np.isfinite(med))
    if not len(ok):
        return None, None
    k = ok[np.argmax(med[ok])]
    return (float(t[ok[0]]), float(med[ok[0]])), (float(t[k]), float(med[k]))


def speed_series(series, out, window=WINDOW, c_r=None):
    """series: {panel title: [(label, [(series, dx), ...]), ...]}; returns the marked values
    {panel: {label: {"initial": (t, v), "max": (t, v), "cracks": n}}} (t in s, v in m/s)."""
    plt = _plt()
    import matplotlib as mpl
    n = len(series)
    fig, axs = plt.subplots(1, n, figsize=(4.4 * n, 4.3), squeeze=False, sharey=True, constrained_layout=True)
    marked = {}
    for ax, (title, cases) in zip(axs[0], series.items()):
        marked[title] = {}
        for k, (label, runs) in enumerate(cases):
            color = mpl.colormaps[CMAP](SERIES_SHADE[label]) if label in SERIES_SHADE else f"C{k}"
            if label == "reference":
                color = "black"
            t, med, q25, q75 = speed_band(runs, window)
            ini, mx = initial_and_max(t, med)
            marked[title][label] = {"initial": ini, "max": mx, "cracks": len(runs)}
            txt = label + f" ({len(runs)} cracks)"
            if ini and mx:
                txt += f": initial {ini[1]:.0f}, max {mx[1]:.0f} m/s"
            ax.fill_between(t * 1e6, q25, q75, color=color, alpha=0.18, lw=0)
            ax.plot(t * 1e6, med, color=color, lw=1.4, label=txt)
            if ini and mx:
                ax.plot(ini[0] * 1e6, ini[1], "o", color=color, ms=5, mec="white", mew=0.6, clip_on=False, zorder=5)
                ax.plot(mx[0] * 1e6, mx[1], "^", color=color, ms=7, mec="white", mew=0.6, clip_on=False, zorder=5)
        if c_r:
            ax.axhline(c_r, color="0.4", lw=0.8, ls=":")
            ax.text(window[0] * 1e6 + 0.5, c_r, "Rayleigh speed", fontsize=7, va="bottom", color="0.3")
        ax.set_xlim(window[0] * 1e6, window[1] * 1e6)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("time [us]", fontsize=8)
        ax.tick_params(labelsize=7)
        # below the panel: the curves fill its lower half
        ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(0.0, -0.13), frameon=False,
                  title="median (line), 25-75 % (band); o initial, ^ maximum", title_fontsize=6.5)
    axs[0][0].set_ylabel("continuous crack speed [m/s]", fontsize=8)
    axs[0][0].set_ylim(0, 3100 if c_r else None)
    fig.savefig(out, dpi=200)
    plt.close(fig)
    return marked


def read_segments(path):
    """The x-y ends [(x1, y1, x2, y2)] [m] of the cracks of a fix peri/precut `write` file."""
    return [(r[0][0], r[0][1], r[1][0], r[1][1]) for r in cracks_vtk.rectangles(pathlib.Path(path).read_text())]


def notch_slots(dx, seeds):
    """Rectangles (x0, y0, x1, y1) [m] of the two slots' missing material as the deck makes them
    (examples/kalthoff-winkler/kw.in: columns within 25 mm .. 25 mm + max(dx, 1.5 mm) deleted
    from the slot's bottom face, the seeds' y, to the top edge)."""
    eps = 1e-3 * dx
    nw = max(dx, 0.0015)
    col_a = math.ceil((0.025 - eps) / dx) * dx
    col_b = math.floor((0.025 + nw - eps) / dx) * dx
    top = 0.1 + 0.5 * dx
    out = []
    for side, (sx, sy) in seeds.items():
        x0, x1 = col_a - 0.5 * dx, col_b + 0.5 * dx
        if sx < 0:
            x0, x1 = -x1, -x0
        out.append((x0, sy, x1, top))
    return out


def layouts(rows, out):
    """rows: {row title: [(panel title, micro-crack file, seeds {'L': (x, y), 'R': ...}, dx,
    zone radius [m] or None)]}: one panel per case, the micro-cracks of both tips."""
    plt = _plt()
    from matplotlib.patches import Circle, Rectangle
    nrow = len(rows)
    ncol = max(len(v) for v in rows.values())
    fig, axs = plt.subplots(nrow, ncol, figsize=(3.3 * ncol, 2.75 * nrow), squeeze=False, constrained_layout=True)
    for ax in axs.flat:
        ax.axis("off")
    for r, (rtitle, panels) in enumerate(rows.items()):
        for c, (title, f, seeds, dx, radius) in enumerate(panels):
            ax = axs[r][c]
            ax.axis("on")
            segs = read_segments(f)
            for x0, y0, x1, y1 in notch_slots(dx, seeds):
                ax.add_patch(Rectangle((x0 * 1e3, y0 * 1e3), (x1 - x0) * 1e3, (y1 - y0) * 1e3, color="0.6", lw=0))
            for sx, sy in seeds.values():
                if radius:
                    ax.add_patch(Circle((sx * 1e3, sy * 1e3), radius * 1e3, fill=False, ls="--", lw=0.7, color="0.45"))
                ax.plot(sx * 1e3, sy * 1e3, "+", color="C3", ms=6, mew=1.0)
            for x1, y1, x2, y2 in segs:
                ax.plot([x1 * 1e3, x2 * 1e3], [y1 * 1e3, y2 * 1e3], color="#1f3b73", lw=1.3, solid_capstyle="butt")
            ax.axhline(100, color="k", lw=0.8)
            ax.set_xlim(-52, 52)
            ax.set_ylim(22, 102)
            ax.set_aspect("equal")
            head = title if title.split(" (")[0] == rtitle else f"{rtitle}: {title}"
            ax.set_title(f"{head}\n{len(segs)} micro-cracks (both tips)", fontsize=8)
            ax.set_xlabel("x [mm]", fontsize=8)
            ax.set_ylabel("y [mm]", fontsize=8)
            ax.tick_params(labelsize=7)
    fig.savefig(out, dpi=200)
    plt.close(fig)
    return out
