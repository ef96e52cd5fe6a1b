#!/usr/bin/env python3
"""Checks the screenshots of the colour-by-group and before/after script tests (tests/app/CMakeLists.txt).

  check_colors.py groups PNG --mode part|zone|shell --count N [--runs-expect I J ...]
      the sidecar says the view is coloured by that mode with N groups; along the middle row of
      the 3D view the model shows as separate runs of pixels (e.g. two disjoint parts), and the
      middle of run k has the hue of group colour I_k of the sidecar's palette (the nearest by
      chromaticity), the runs' colours differing from each other
  check_colors.py shaded PNG
      the same row in plain shading: the runs have one (front-face) hue, so the colours above
      come from the mode, not from the lighting
  check_colors.py before-after BEFORE.png AFTER.png --stage STAGE
      BEFORE shows the stage's input (sidecar show_before) with the stage's flagged overlay
      (orange pixels in the view), no changed (green-tinted) facets, the changed sets named as
      drawn on the output only, and boundary edges; AFTER shows its output without boundary
      edges, its centre pixel on a changed (green-tinted) facet
Pixels are read with ImageMagick (`convert PNG ppm:-`). Exit 0 if every check passes, 1 otherwise.
"""
import argparse
import json
import sys

from checks import Checks, read_ppm


def load(png, convert):
    w, h, px = read_ppm(png, convert, "check_colors")
    with open(png + ".json") as f:
        side = json.load(f)
    return side, w, h, px


def distance(a, b):
    return max(abs(a[0] - b[0]), abs(a[1] - b[1]), abs(a[2] - b[2]))


def chroma(c):
    """The colour scaled to its brightest channel: shading (a factor) leaves it nearly as is."""
    top = max(max(c), 1)
    return tuple(255.0 * v / top for v in c)


def greenish(c):
    return c[1] > c[0] + 40 and c[1] > c[2] + 40


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["groups", "shaded", "before-after"])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--mode")
    ap.add_argument("--count", type=int)
    ap.add_argument("--runs-expect", type=int, nargs="*", default=[0, 1])
    ap.add_argument("--stage", default="gaps")
    ap.add_argument("--min-pixels", type=int, default=40)
    ap.add_argument("--convert", default="convert")
    a = ap.parse_args()
    check = Checks("check_colors")

    def row_runs(side, w, px):
        """Runs of model pixels along the middle row of the 3D view: (first, last) x."""
        vx, vy, vw, vh = side["view_rect"]
        bg = tuple(side["colors"]["background"])
        y = vy + vh // 2
        runs, start = [], None
        for x in range(vx, vx + vw):
            i = 3 * (y * w + x)
            on = distance((px[i], px[i + 1], px[i + 2]), bg) > 30
            if on and start is None:
                start = x
            if not on and start is not None:
                if x - start >= 8:  # not a stray edge pixel
                    runs.append((start, x - 1))
                start = None
        if start is not None:
            runs.append((start, vx + vw - 1))
        return y, runs

    def pixel(w, px, x, y):
        i = 3 * (y * w + x)
        return px[i], px[i + 1], px[i + 2]

    if a.what in ("groups", "shaded"):
        side, w, h, px = load(a.files[0], a.convert)
        y, runs = row_runs(side, w, px)
        n = len(a.runs_expect) if a.what == "groups" else 2
        check(len(runs) >= n, f"{len(runs)} runs of model pixels along row {y}: {runs} (>= {n})")
        if len(runs) < n:
            return check.finish()
        picks = [runs[0], runs[-1]] if n == 2 else runs[:n]
        colours = [pixel(w, px, (r0 + r1) // 2, y) for r0, r1 in picks]
        if a.what == "shaded":
            check(side["color_mode"] == "shaded", f"colour mode {side['color_mode']}")
            front = chroma(side["colors"]["front_face"])
            for c in colours:
                check(distance(chroma(c), front) < 40, f"run colour {c} has the front-face hue {side['colors']['front_face']}")
            return check.finish()
        check(side["color_mode"] == a.mode, f"colour mode {side['color_mode']} is {a.mode}")
        groups = side["groups"]
        check(groups["count"] == a.count, f"{groups['count']} groups coloured, expected {a.count}")
        palette = groups["colors"]
        if not palette:
            return check.finish()
        for k, (c, want) in enumerate(zip(colours, a.runs_expect)):
            near = min(range(len(palette)), key=lambda i: distance(chroma(c), chroma(palette[i])))
            check(near == want, f"run {k} at x {picks[k]}: {c} nearest to group {near} {palette[near]} (want {want})")
        for i in range(len(colours)):
            for j in range(i):
                check(distance(colours[i], colours[j]) > 40, f"runs {j} and {i} differ: {colours[j]} / {colours[i]}")
        return check.finish()

    before, bw, bh, bpx = load(a.files[0], a.convert)
    after, aw, ah, apx = load(a.files[1], a.convert)
    for name, side in (("before", before), ("after", after)):
        o = side["stage_overlay"]
        check(o["stage"] == a.stage, f"{name}: overlay of stage {o['stage']!r}")
        check(o["side"] == name, f"{name}: overlay drawn on the {o['side']} surface")
    check(before["show_before"] and not after["show_before"], "show_before on, then off")
    flagged = tuple(before["colors"]["stage_flagged"])

    def count(side, w, px, pred):
        vx, vy, vw, vh = side["view_rect"]
        n = 0
        for y in range(vy, vy + vh):
            for x in range(vx, vx + vw):
                n += pred(pixel(w, px, x, y))
        return n

    bo, ao = before["stage_overlay"], after["stage_overlay"]
    check(bo["flagged_edges"] > 0, f"before: {bo['flagged_edges']} flagged overlay edges")
    check(bo["changed_facets"] == 0 and any(k.startswith("changed ") for k in bo["skipped"]),
          f"before: changed sets left to the output ({bo['skipped']})")
    check(ao["changed_facets"] > 0, f"after: {ao['changed_facets']} changed facets tinted")
    n_flag = count(before, bw, bpx, lambda c: distance(c, flagged) <= 40)
    check(n_flag >= a.min_pixels, f"before: {n_flag} flagged-overlay pixels {flagged} (>= {a.min_pixels})")
    n_green_before = count(before, bw, bpx, greenish)
    check(n_green_before == 0, f"before: {n_green_before} green (changed) pixels")
    check(before["drawn_edges"]["boundary_edge"] > 0, f"before: {before['drawn_edges']['boundary_edge']} boundary edges (the gap)")
    check(after["drawn_edges"]["boundary_edge"] == 0, f"after: {after['drawn_edges']['boundary_edge']} boundary edges")
    vx, vy, vw, vh = after["view_rect"]
    centre_after = pixel(aw, apx, vx + vw // 2, vy + vh // 2)
    centre_before = pixel(bw, bpx, vx + vw // 2, vy + vh // 2)
    check(greenish(centre_after), f"after: centre pixel {centre_after} on a changed (green-tinted) facet")
    check(not greenish(centre_before), f"before: centre pixel {centre_before} is the surface seen through the gap")
    n_green_after = count(after, aw, apx, greenish)
    check(n_green_after >= 10 * a.min_pixels, f"after: {n_green_after} green-tinted pixels")
    return check.finish()



if __name__ == "__main__":
    sys.exit(main())
