#!/usr/bin/env python3
"""Writes the closed triangle meshes (ASCII STL, metres) of the 3-D die-filling rig of
data/scenarios/die_filling_3d.toml: paper A's rig (shoe 50 x 55 mm, die 20 x 24 mm,
fill shoe 5 mm before the die), 20 mm deep between the faces (z = 0 to 20 mm).

  die_filling_3d_plate.stl  the base plate, top at y = 0, with the die's pocket
                            (x 55 to 75 mm, 24 mm deep, z 0 to 20 mm): the die's floor,
                            walls and faces are the pocket's sides
  die_filling_3d_shoe.stl   the fill shoe at rest: back wall, lid and front wall, 4 mm
                            thick, around x 0 to 50 mm and y 0 to 55 mm, standing on the
                            plate, over the depth and 4 mm beyond it

The shoe's dummy particles nearest to its bottom face, which lies on the plate, are
dropped (solver3d: a moving wall's dummy whose nearest surface point is on a fixed
wall), so the shoe ends on the plate as the 2-D shoe's walls do. The shoe's faces
(z = 0 and z = 20 mm, sand on Plexiglas) are boxes of the scenario file.

Each solid is a union of cells of a rectilinear grid, and its surface the cell faces
between solid and empty cells, so that every edge is shared by exactly two triangles.
Usage: make-die-filling-3d-meshes.py [OUTPUT_DIR] (default: data/scenarios).
"""

import itertools
import os
import sys

SHOE_W, SHOE_H = 0.05, 0.055
GAP, DIE_W, DIE_D = 0.005, 0.02, 0.024
DEPTH = 0.02
WALL = 0.004        # the shoe's wall thickness and the plate beyond the faces
PLATE = 0.008       # the plate under the die's floor
DIE_LEFT = SHOE_W + GAP
DIE_RIGHT = DIE_LEFT + DIE_W
TRAVEL = 2.0 * GAP + DIE_W + SHOE_W  # the shoe's forward pass
PLATE_START, PLATE_END = -SHOE_W, DIE_RIGHT + SHOE_W + 0.02 + TRAVEL


def grid_surface(xs, ys, zs, solid):
    """Outward triangles of the union of the solid cells (i, j, k) of the grid."""
    breaks = (xs, ys, zs)
    shape = (len(xs) - 1, len(ys) - 1, len(zs) - 1)

    def is_solid(c):
        return all(0 <= c[a] < shape[a] for a in range(3)) and solid(*c)

    tris = []
    for cell in itertools.product(*(range(n) for n in shape)):
        if not solid(*cell):
            continue
        for axis in range(3):
            for step in (-1, 1):
                other = list(cell)
                other[axis] += step
                if is_solid(other):
                    continue
                # The face of the cell towards `other`, wound so that its normal points
                # there (out of the solid).
                b, c = (axis + 1) % 3, (axis + 2) % 3
                at = breaks[axis][cell[axis] + (1 if step > 0 else 0)]
                lo_b, hi_b = breaks[b][cell[b]], breaks[b][cell[b] + 1]
                lo_c, hi_c = breaks[c][cell[c]], breaks[c][cell[c] + 1]
                corners = [(lo_b, lo_c), (hi_b, lo_c), (hi_b, hi_c), (lo_b, hi_c)]
                if step < 0:
                    corners.reverse()
                quad = []
                for u, v in corners:
                    p = [0.0, 0.0, 0.0]
                    p[axis], p[b], p[c] = at, u, v
                    quad.append(tuple(p))
                tris.append([quad[0], quad[1], quad[2]])
                tris.append([quad[0], quad[2], quad[3]])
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
    zs = [-WALL, 0.0, DEPTH, DEPTH + WALL]
    # The plate: every cell but the pocket (x between the die's edges, above its floor,
    # between the faces).
    plate = grid_surface([PLATE_START, DIE_LEFT, DIE_RIGHT, PLATE_END],
                         [-DIE_D - PLATE, -DIE_D, 0.0], zs,
                         lambda i, j, k: not (i == 1 and j == 1 and k == 1))
    # The shoe: back wall, front wall and lid over the whole depth; the cavity open below.
    shoe = grid_surface([-WALL, 0.0, SHOE_W, SHOE_W + WALL],
                        [0.0, SHOE_H, SHOE_H + WALL], zs,
                        lambda i, j, k: not (i == 1 and j == 0))
    write_stl(os.path.join(out, "die_filling_3d_plate.stl"), "plate", plate)
    write_stl(os.path.join(out, "die_filling_3d_shoe.stl"), "shoe", shoe)


if __name__ == "__main__":
    main()
