#!/usr/bin/env python3
"""Checks a viewer screenshot against the PNG.json sidecar the viewer writes next to it.

The sidecar says where the 3D view is and which colours were used, so the checks do not guess
the layout:
  * the centre of the 3D view shows the model (differs from the background), and most of a box
    around it does too;
  * boundary-edge pixels (yellow/orange) are present in the 3D view when boundary edges were
    drawn -- the legend swatch in the panel does not count;
  * the panel (left of the 3D view) is drawn, i.e. is not a flat colour.
Pixels are read with ImageMagick (`convert PNG ppm:-`): python3 has no PIL here.
Exit 0 if every check passes, 1 otherwise.
"""
import argparse
import json
import sys

from checks import Checks, read_ppm



def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("png")
    ap.add_argument("--expect-boundary-edges", type=int,
                    help="number of boundary edges the viewer must report having drawn")
    ap.add_argument("--min-boundary-pixels", type=int, default=100)
    ap.add_argument("--expect-wireframe", choices=["on", "off"])
    ap.add_argument("--convert", default="convert", help="ImageMagick's convert")
    args = ap.parse_args()

    with open(args.png + ".json") as f:
        side = json.load(f)
    w, h, px = read_ppm(args.png, args.convert, "check_screenshot")
    check = Checks("check_screenshot")

    def pixel(x, y):
        i = 3 * (y * w + x)
        return px[i], px[i + 1], px[i + 2]

    def distance(a, b):
        return max(abs(a[0] - b[0]), abs(a[1] - b[1]), abs(a[2] - b[2]))

    check((w, h) == (side["width"], side["height"]), f"image is {w}x{h} as the sidecar says")
    vx, vy, vw, vh = side["view_rect"]
    bg = tuple(side["colors"]["background"])
    boundary = tuple(side["colors"]["boundary_edge"])

    # The model in the centre of the 3D view.
    cx, cy = vx + vw // 2, vy + vh // 2
    centre = pixel(cx, cy)
    check(distance(centre, bg) > 30, f"centre pixel ({cx},{cy}) = {centre} differs from the background {bg}")
    covered = total = 0
    for y in range(cy - vh // 10, cy + vh // 10, 2):
        for x in range(cx - vw // 10, cx + vw // 10, 2):
            total += 1
            covered += distance(pixel(x, y), bg) > 30
    check(covered >= 0.5 * total, f"{100 * covered // total}% of the central box shows the model")

    # Boundary edges, counted inside the 3D view only.
    drawn = side["drawn_edges"]["boundary_edge"]
    if args.expect_boundary_edges is not None:
        check(drawn == args.expect_boundary_edges,
              f"viewer drew {drawn} boundary edges, expected {args.expect_boundary_edges}")
    edge_pixels = 0
    for y in range(vy, vy + vh):
        row = 3 * y * w
        for x in range(vx, vx + vw):
            i = row + 3 * x
            if (abs(px[i] - boundary[0]) <= 40 and abs(px[i + 1] - boundary[1]) <= 40
                    and abs(px[i + 2] - boundary[2]) <= 40):
                edge_pixels += 1
    if drawn > 0:
        check(edge_pixels >= args.min_boundary_pixels,
              f"{edge_pixels} boundary-edge pixels {boundary} in the 3D view (>= {args.min_boundary_pixels})")
    else:
        print(f"info {edge_pixels} boundary-coloured pixels; no boundary edges drawn")

    # The panel is drawn: several distinct colours left of the 3D view.
    colours = set()
    for y in range(0, h, 4):
        for x in range(0, vx, 4):
            colours.add(pixel(x, y))
    check(vx > 0 and len(colours) >= 3, f"panel ({vx} px wide) has {len(colours)} distinct colours")

    if args.expect_wireframe:
        check(side["wireframe"] == (args.expect_wireframe == "on"),
              f"wireframe is {'on' if side['wireframe'] else 'off'}")

    return check.finish(f" for {args.png}")


if __name__ == "__main__":
    sys.exit(main())
