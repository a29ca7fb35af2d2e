#!/usr/bin/env python3
"""Writes a drinking glass as a closed, manifold, outward-oriented triangle mesh (.obj).

The glass is a solid of revolution about the y axis (y up, metres, standing on y = 0): a profile
runs from the centre of the outer bottom out along the underside, up the (slightly flared) outer
wall, over a rounded rim, down the inner wall and in across the top of the thick bottom to the
axis. Revolved, the two ends of the profile are the two points where it meets the axis, so the
surface is one closed sphere-like sheet: every edge has exactly two triangles. The script checks
that (and that the signed volume is positive, i.e. the triangles face outward) before writing.

    scripts/make_glass.py                   # writes cases/meshes/glass.obj with the defaults
    scripts/make_glass.py -o my.obj --height 0.2 --segments 96
"""
import argparse
import math
import os
import sys


def profile(a):
    """(r, y) points from the outer bottom centre to the inner bottom centre."""
    t, b, h = a.wall, a.bottom, a.height
    rb, rt = a.bottom_radius, a.top_radius
    top = h - t / 2  # where the walls meet the rim's half circle

    def outer(y):  # outer radius at height y: the flare
        return rb + (rt - rb) * y / top

    def steps(length):
        return max(1, math.ceil(length / a.step))

    pts = []
    n = steps(rb)  # underside, from the axis out
    pts += [(rb * i / n, 0.0) for i in range(n)]
    n = steps(math.hypot(rt - rb, top))  # outer wall, up
    pts += [(outer(top * i / n), top * i / n) for i in range(n)]
    n = max(4, steps(math.pi * t / 2))  # rim: half circle from outside to inside
    cx = rt - t / 2
    pts += [(cx + t / 2 * math.cos(math.pi * i / n), top + t / 2 * math.sin(math.pi * i / n))
            for i in range(n)]
    n = steps(math.hypot(rt - rb, top - b))  # inner wall, down
    pts += [(outer(top - (top - b) * i / n) - t, top - (top - b) * i / n) for i in range(n)]
    ri = outer(b) - t
    n = steps(ri)  # top of the bottom, in to the axis
    pts += [(ri * (1 - i / n), b) for i in range(n + 1)]
    assert pts[0][0] == 0 and pts[-1][0] == 0
    return pts


def revolve(pts, segments):
    """Vertices and triangles of the profile revolved about y; the end points on the axis once."""
    verts, ring_of = [], []
    for k, (r, y) in enumerate(pts):
        if k in (0, len(pts) - 1):
            ring_of.append([len(verts)] * segments)
            verts.append((0.0, y, 0.0))
            continue
        ring = []
        for j in range(segments):
            phi = 2 * math.pi * j / segments
            ring.append(len(verts))
            verts.append((r * math.cos(phi), y, -r * math.sin(phi)))
        ring_of.append(ring)
    tris = []
    for k in range(len(pts) - 1):
        lo, hi = ring_of[k], ring_of[k + 1]
        for j in range(segments):
            j1 = (j + 1) % segments
            quad = [lo[j], lo[j1], hi[j1], hi[j]]
            for tri in ([quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]):
                if len(set(tri)) == 3:  # the fans at the axis lose one of the two
                    tris.append(tri)
    return verts, tris


def signed_volume(verts, tris):
    v = 0.0
    for a, b, c in tris:
        (ax, ay, az), (bx, by, bz), (cx, cy, cz) = verts[a], verts[b], verts[c]
        v += ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
    return v / 6


def check_closed(tris):
    uses = {}
    for t in tris:
        for i in range(3):
            e = tuple(sorted((t[i], t[(i + 1) % 3])))
            uses[e] = uses.get(e, 0) + 1
    bad = [e for e, n in uses.items() if n != 2]
    if bad:
        sys.exit(f"make_glass: {len(bad)} edges not shared by exactly two triangles")


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("-o", "--output", default=os.path.join(root, "cases", "meshes", "glass.obj"))
    p.add_argument("--height", type=float, default=0.12, help="m, floor to rim top")
    p.add_argument("--bottom-radius", type=float, default=0.035, help="m, outside at the floor")
    p.add_argument("--top-radius", type=float, default=0.042, help="m, outside below the rim")
    p.add_argument("--wall", type=float, default=0.005, help="m, wall thickness")
    p.add_argument("--bottom", type=float, default=0.012, help="m, thickness of the bottom")
    p.add_argument("--segments", type=int, default=64, help="around the axis")
    p.add_argument("--step", type=float, default=0.005, help="m, longest step along the profile")
    a = p.parse_args()
    if not (0 < a.wall < a.bottom_radius and 0 < a.bottom < a.height - a.wall and a.segments >= 3):
        sys.exit("make_glass: need 0 < wall < bottom radius, 0 < bottom < height - wall, "
                 "segments >= 3")
    verts, tris = revolve(profile(a), a.segments)
    check_closed(tris)
    vol = signed_volume(verts, tris)
    if vol < 0:  # face outward
        tris = [[t[0], t[2], t[1]] for t in tris]
        vol = -vol
    os.makedirs(os.path.dirname(os.path.abspath(a.output)), exist_ok=True)
    with open(a.output, "w") as f:
        f.write("# A drinking glass for sph's pour_into_glass case, written by scripts/make_glass.py\n")
        f.write(f"# height {a.height} m, outer radius {a.bottom_radius}..{a.top_radius} m, wall "
                f"{a.wall} m, bottom {a.bottom} m; y up, standing on y = 0, axis x = z = 0\n")
        f.write(f"# {len(verts)} vertices, {len(tris)} triangles, volume {vol:.6g} m^3, closed\n")
        for x, y, z in verts:
            f.write(f"v {x:.6f} {y:.6f} {z:.6f}\n")
        for t in tris:
            f.write(f"f {t[0] + 1} {t[1] + 1} {t[2] + 1}\n")
    print(f"{a.output}: {len(verts)} vertices, {len(tris)} triangles, volume {vol:.6g} m^3")


if __name__ == "__main__":
    main()
