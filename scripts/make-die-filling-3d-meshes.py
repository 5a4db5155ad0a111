#!/usr/bin/env python3
"""Writes the closed triangle meshes (ASCII STL, metres) of the 3-D die-filling rig in
data/scenarios/die_filling_3d.toml: paper A's rig (shoe 50 x 55 mm, die 20 x 24 mm),
20 mm deep between the faces.

  die_filling_3d_plate.stl  the base plate with the die's pocket: its profile in x-y
                            (the plate's top at y = 0, the pocket from x = 55 to 75 mm,
                            24 mm deep) extruded over the whole depth and beyond it
  die_filling_3d_shoe.stl   the fill shoe at rest: back wall, lid and front wall, 4 mm
                            thick, inside x 0 to 50 mm and y 0 to 55 mm, extruded over
                            the depth and beyond it

The die's and the shoe's faces (z = 0 and z = 20 mm) are boxes of the scenario file.
Usage: make-die-filling-3d-meshes.py [OUTPUT_DIR] (default: data/scenarios).
"""

import os
import sys

SHOE_W, SHOE_H = 0.05, 0.055
GAP, DIE_W, DIE_D = 0.005, 0.02, 0.024
DEPTH = 0.02
T = 0.004  # wall and plate thickness beyond the surfaces (at least the dummy layers)
DIE_LEFT = SHOE_W + GAP
DIE_RIGHT = DIE_LEFT + DIE_W
TRAVEL = 2.0 * GAP + DIE_W + SHOE_W  # the shoe's forward pass
PLATE_START, PLATE_END = -SHOE_W, DIE_RIGHT + SHOE_W + 0.02 + TRAVEL
Z0, Z1 = -T, DEPTH + T


def area(poly):
    return 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(poly, poly[1:] + poly[:1]))


def ear_clip(poly):
    """Triangles (index triples) of a simple counter-clockwise polygon."""
    idx = list(range(len(poly)))
    tris = []

    def convex(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) > 0

    def inside(p, a, b, c):
        def side(u, v, w):
            return (v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0])
        return side(a, b, p) >= 0 and side(b, c, p) >= 0 and side(c, a, p) >= 0

    while len(idx) > 3:
        for k in range(len(idx)):
            i, j, l = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            a, b, c = poly[i], poly[j], poly[l]
            if not convex(a, b, c):
                continue
            if any(inside(poly[m], a, b, c) for m in idx if m not in (i, j, l)):
                continue
            tris.append((i, j, l))
            idx.pop(k)
            break
        else:
            sys.exit("polygon could not be triangulated")
    tris.append(tuple(idx))
    return tris


def extrude(poly):
    """Outward-facing triangles of the polygon (counter-clockwise in x-y) from Z0 to Z1."""
    if area(poly) < 0:
        poly = poly[::-1]
    tris = []
    for i, j, k in ear_clip(poly):
        top = [poly[i], poly[j], poly[k]]
        tris.append([(p[0], p[1], Z1) for p in top])            # normal +z
        tris.append([(p[0], p[1], Z0) for p in top[::-1]])      # normal -z
    for a, b in zip(poly, poly[1:] + poly[:1]):
        # The side below edge a -> b faces right of it: outward for a counter-clockwise
        # polygon.
        tris.append([(a[0], a[1], Z0), (b[0], b[1], Z0), (b[0], b[1], Z1)])
        tris.append([(a[0], a[1], Z0), (b[0], b[1], Z1), (a[0], a[1], Z1)])
    return tris


def write_stl(path, name, tris):
    with open(path, "w") as f:
        f.write("solid %s\n" % name)
        for t in tris:
            f.write("  facet normal 0 0 0\n    outer loop\n")
            for p in t:
                f.write("      vertex %.9g %.9g %.9g\n" % p)
            f.write("    endloop\n  endfacet\n")
        f.write("endsolid %s\n" % name)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "data", "scenarios")
    bottom = -DIE_D - T
    plate = [(PLATE_START, bottom), (PLATE_END, bottom), (PLATE_END, 0.0), (DIE_RIGHT, 0.0),
             (DIE_RIGHT, -DIE_D), (DIE_LEFT, -DIE_D), (DIE_LEFT, 0.0), (PLATE_START, 0.0)]
    shoe = [(-T, 0.0), (0.0, 0.0), (0.0, SHOE_H), (SHOE_W, SHOE_H), (SHOE_W, 0.0),
            (SHOE_W + T, 0.0), (SHOE_W + T, SHOE_H + T), (-T, SHOE_H + T)]
    write_stl(os.path.join(out, "die_filling_3d_plate.stl"), "plate", extrude(plate))
    write_stl(os.path.join(out, "die_filling_3d_shoe.stl"), "shoe", extrude(shoe))


if __name__ == "__main__":
    main()
