"""The crescent benchmark's variants (paper Sec. 3.1, Fig. 5): micro-cracks on arcs about the right
notch tip, the left tip mirrored. Pure Python: geometry only, imports no LAMMPS, runs nothing.

The paper gives the pattern only as a figure ("placed around the notch tip and along the main
crack path"), so the variants span the choices it leaves open. The placement rule, the same for
every variant and every seed:

  arcs      radius r_k = R0 + k s (R0 = 8 mm, s = L + gap), k = 0, 1, ... while r_k <= reach
  centre    the point where the reference crack path (the reference run at 1 mm, its path at
            91.35 us: crescents/reference_path.txt) first reaches the distance r_k from the tip:
            the arcs follow the path the crack takes without micro-cracks
  cracks    three per arc, at arc lengths -s, 0, +s from the centre
  direction tangential (along the arc: across the path) or radial (along the radius: with it)
  kept      a crack closer than CLEAR to the notch slot or to a side of the plate is left out

  factors   length L 2, 3, 5 mm; gap between neighbouring cracks 3 or 6 mm; reach 24 mm (about
            the tip, like the arcs pattern crescents/arcs.in), 40 or 60 mm (along the path);
            tangential or radial: 36 variants, named L<L>_<reach>_<direction>_g<gap>
            (L3_r40_tangential_g3, the deck's default)

Coordinates are offsets from the right notch tip (the deck's v_xnotch, v_ytip) in metres.
"""
import math
import pathlib

from .kw import KWDIR

DIR = KWDIR / "crescents"               # the generated includes (not in kw.deck_hash's glob)
PATH_FILE = DIR / "reference_path.txt"
R0 = 0.008                              # first arc [m], as the arcs pattern
LENGTHS = {"L2": 0.002, "L3": 0.003, "L5": 0.005}
GAPS = {"g3": 0.003, "g6": 0.006}
REACHES = {"r24": 0.024, "r40": 0.040, "r60": 0.060}
DIRECTIONS = ("tangential", "radial")
CLEAR = 0.0025                          # least distance to the slot and the plate's sides [m]
# the plate about the right tip at 1 mm (offsets): x from -100 - 25.5 to 100 - 25.5 mm, y from
# -49.5 to 50.5 mm; the slot |x| <= 0.75 mm above the tip (y >= 0)
PLATE = (-0.1255, 0.0745, -0.0495, 0.0505)
SLOT_HALF = 0.00075


def variant_names():
    return [f"{ln}_{rn}_{d}_{gn}" for ln in LENGTHS for rn in REACHES for d in DIRECTIONS for gn in GAPS]


def parse(name):
    """(length, reach, direction, gap) of a variant name; ValueError naming the name otherwise."""
    parts = name.split("_")
    if (len(parts) != 4 or parts[0] not in LENGTHS or parts[1] not in REACHES or parts[2] not in DIRECTIONS
            or parts[3] not in GAPS):
        raise ValueError(f"unknown crescent variant '{name}': L2|L3|L5 _ r24|r40|r60 _ tangential|radial _ g3|g6")
    return LENGTHS[parts[0]], REACHES[parts[1]], parts[2], GAPS[parts[3]]


def read_path(path=PATH_FILE):
    """The reference path as [(x, y)] offsets from the tip [m], starting at the tip (0, 0)."""
    pts = [(0.0, 0.0)]
    for line in pathlib.Path(path).read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            x, y = map(float, line.split()[:2])
            pts.append((x, y))
    return pts


def crossing(path, r):
    """The first point of the polyline path at distance r from the tip (linear along the segment
    that crosses it); ValueError when the path never gets that far."""
    for (x0, y0), (x1, y1) in zip(path, path[1:]):
        d0, d1 = math.hypot(x0, y0), math.hypot(x1, y1)
        if d0 <= r <= d1 and d1 > d0:
            # solve |p0 + u (p1 - p0)| = r for u in [0, 1]
            ax, ay = x1 - x0, y1 - y0
            a, b, c = ax * ax + ay * ay, 2 * (x0 * ax + y0 * ay), x0 * x0 + y0 * y0 - r * r
            u = (-b + math.sqrt(max(b * b - 4 * a * c, 0.0))) / (2 * a)
            return x0 + u * ax, y0 + u * ay
    raise ValueError(f"the reference path ends {math.hypot(*path[-1]) * 1e3:.1f} mm from the tip, before {r * 1e3:g} mm")


def point_segment_distance(px, py, seg):
    x1, y1, x2, y2 = seg
    ax, ay = x2 - x1, y2 - y1
    u = max(0.0, min(1.0, ((px - x1) * ax + (py - y1) * ay) / (ax * ax + ay * ay)))
    return math.hypot(px - x1 - u * ax, py - y1 - u * ay)


def segment_distance(s, t):
    """Least distance between two segments (x1, y1, x2, y2) of the plane."""
    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    p1, p2, q1, q2 = s[:2], s[2:], t[:2], t[2:]
    if cross(p1, p2, q1) * cross(p1, p2, q2) < 0 and cross(q1, q2, p1) * cross(q1, q2, p2) < 0:
        return 0.0
    return min(point_segment_distance(*p1, t), point_segment_distance(*p2, t),
               point_segment_distance(*q1, s), point_segment_distance(*q2, s))


def clearance(seg):
    """Distance of a crack (offsets) to the notch slot and to the plate's sides."""
    x1, y1, x2, y2 = seg
    xlo, xhi, ylo, yhi = PLATE
    edges = min(min(x1, x2) - xlo, xhi - max(x1, x2), min(y1, y2) - ylo, yhi - max(y1, y2))
    # the slot: the rectangle |x| <= SLOT_HALF, y >= 0; distance to its boundary segments
    slot = min(segment_distance(seg, (-SLOT_HALF, 0.0, SLOT_HALF, 0.0)),
               segment_distance(seg, (-SLOT_HALF, 0.0, -SLOT_HALF, yhi)),
               segment_distance(seg, (SLOT_HALF, 0.0, SLOT_HALF, yhi)))
    return min(edges, slot)


def segments(name, path=None):
    """(kept, dropped): the variant's cracks [(x1, y1, x2, y2)] about the right tip, and how many
    the clearance rule left out."""
    length, reach, direction, gap = parse(name)
    path = read_path() if path is None else path
    s = length + gap
    kept, dropped = [], 0
    k = 0
    while R0 + k * s <= reach + 1e-12:
        r = R0 + k * s
        cx, cy = crossing(path, r)
        theta = math.atan2(cy, cx)
        for j in (-1, 0, 1):
            a = theta + j * s / r
            px, py = r * math.cos(a), r * math.sin(a)
            ux, uy = (-math.sin(a), math.cos(a)) if direction == "tangential" else (math.cos(a), math.sin(a))
            h = 0.5 * length
            seg = (px - h * ux, py - h * uy, px + h * ux, py + h * uy)
            if clearance(seg) < CLEAR:
                dropped += 1
            else:
                kept.append(seg)
        k += 1
    return kept, dropped


def least_gap(segs):
    """Least distance between two cracks of a pattern (inf for fewer than two)."""
    return min((segment_distance(a, b) for i, a in enumerate(segs) for b in segs[i + 1:]), default=math.inf)


def header(name):
    length, reach, direction, gap = parse(name)
    return [f"# Crescent variant {name} (paper Sec. 3.1): generated by `python3 -m pericrack study crescent gen`.",
            f"# {direction.capitalize()} {length * 1e3:g} mm through-thickness micro-cracks, three per arc, on arcs",
            f"# {R0 * 1e3:g} + k {(length + gap) * 1e3:g} mm <= {reach * 1e3:g} mm about each notch tip, centred where the",
            "# 1 mm reference crack path crosses each arc (crescents/reference_path.txt); gap between",
            f"# neighbouring cracks {gap * 1e3:g} mm. Left notch = mirror image. Offsets from the tip (v_xnotch, v_ytip)."]
