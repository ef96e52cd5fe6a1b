#!/usr/bin/env python3
"""make_fine_cube.py OUT.stl M - writes the cube [-1,1]^3 as a binary STL with every face split
into M x M squares of two triangles (12 M^2 facets, closed, outward), for the viewer's
large-model tests (M = 200: 480 000 facets, above the viewer's coarse stand-in threshold).
Deterministic; pure python (no numpy needed)."""
import struct
import sys


def main():
    out, m = sys.argv[1], int(sys.argv[2])
    facets = []
    for axis in range(3):
        for side in (-1.0, 1.0):
            def point(a, b):
                p = [0.0, 0.0, 0.0]
                p[axis] = side
                p[(axis + 1) % 3] = -1.0 + 2.0 * a / m
                p[(axis + 2) % 3] = -1.0 + 2.0 * b / m
                return p
            normal = [0.0, 0.0, 0.0]
            normal[axis] = side
            # (axis+1, axis+2, axis) is right-handed: counter-clockwise seen from +axis.
            for i in range(m):
                for j in range(m):
                    q = [point(i, j), point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)]
                    for t in ((0, 1, 2), (0, 2, 3)):
                        tri = [q[k] for k in (t if side > 0 else (t[0], t[2], t[1]))]
                        facets.append(normal + tri[0] + tri[1] + tri[2])
    with open(out, "wb") as f:
        f.write(b"fine cube".ljust(80, b" "))
        f.write(struct.pack("<I", len(facets)))
        record = struct.Struct("<12fH")
        f.write(b"".join(record.pack(*v, 0) for v in facets))
    return 0


if __name__ == "__main__":
    sys.exit(main())
