#!/usr/bin/env python3
"""Checks the screenshots and files of a scripted mesher session (tests/app/CMakeLists.txt).

  check_mesh.py preview PNG [--phase P]
      the sidecar says a mesh was running and held at phase P with a non-empty live preview,
      and the 3D view shows a model (its centre region differs from the background)
  check_mesh.py colormap PNG --mode deviation|quality [--min-fraction F]
      the sidecar has a mesher result drawn in that colour mode, and at least F of the model's
      pixels in the 3D view are strongly coloured (ramp colours, unlike the grey-blue shading)
  check_mesh.py features PNG [--min-pixels N]
      feature-edge pixels (the sidecar's colour) in the 3D view, and feature edges were drawn
  check_mesh.py feature-edit DETECTED.png REMOVED.png UNDONE.png REMOVED.json
      detected features (edges, curves, corners drawn as points); fewer feature edges drawn after
      the curve removal, the same again after undo; the edit's report lists the removed edges
  check_mesh.py features-used MESHED_DETECTED.png MESHED_EDITED.png DETECTED.png REMOVED.png
      both are mesher results, meshed with exactly the detected / the edited feature edges
  check_mesh.py report JSON PNG
      the exported report has the mesher's stage and its triangle count matches the sidecar
Pixels are read with ImageMagick (`convert PNG ppm:-`). Exit 0 if every check passes, 1 otherwise.
"""
import argparse
import json
import sys

from checks import Checks, read_ppm



def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["preview", "colormap", "features", "feature-edit", "features-used", "report"])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--phase", default="improvement")
    ap.add_argument("--mode", choices=["deviation", "quality"])
    ap.add_argument("--min-fraction", type=float, default=0.6)
    ap.add_argument("--min-pixels", type=int, default=100)
    ap.add_argument("--convert", default="convert")
    a = ap.parse_args()
    check = Checks("check_mesh")

    if a.what == "report":
        with open(a.files[0]) as f:
            report = json.load(f)
        with open(a.files[1] + ".json") as f:
            side = json.load(f)
        stages = [r["stage"] for r in report["reports"]]
        check("advancing_front" in stages, f"mesher report in {stages}")
        mesher = next((r for r in report["reports"] if r["stage"] == "advancing_front"), {"counts": {}})
        tri = mesher["counts"].get("triangles")
        check(side.get("model") and side["model"].get("mesh") and tri == side["model"]["mesh"]["triangles"],
              f"report triangles {tri} = sidecar {side.get('model', {}).get('mesh', {}).get('triangles')}")
        return check.finish()

    if a.what == "features-used":
        sides = []
        for png in a.files[:4]:
            with open(png + ".json") as f:
                sides.append(json.load(f))
        meshes = [(s.get("model") or {}).get("mesh") or {} for s in sides[:2]]
        detected, removed = [(s["model"].get("features") or {}).get("feature_edges") for s in sides[2:4]]
        check(all(meshes), "both screenshots show a mesher result")
        if all(meshes):
            check(meshes[0]["input_feature_edges"] == detected,
                  f"meshed with the detected features: {meshes[0]['input_feature_edges']} = {detected} edges")
            check(meshes[1]["input_feature_edges"] == removed and removed < detected,
                  f"meshed with the edited features: {meshes[1]['input_feature_edges']} = {removed} edges")
            check(meshes[0]["closed_manifold_oriented"], "the mesh with the detected features is closed")
        return check.finish()

    if a.what == "feature-edit":
        sides = []
        for png in a.files[:3]:
            with open(png + ".json") as f:
                sides.append(json.load(f))
        drawn = [s["drawn_edges"].get("feature_edge", 0) for s in sides]
        feats = sides[0]["model"].get("features") or {}
        check(feats.get("curves", 0) > 0 and drawn[0] > 0, f"detected: {feats}, {drawn[0]} edges drawn")
        check(sides[0]["corner_points"] > 0, f"{sides[0]['corner_points']} corners drawn as points")
        check(drawn[1] < drawn[0], f"after the curve removal {drawn[1]} < {drawn[0]} feature edges drawn")
        check(drawn[2] == drawn[0], f"after undo {drawn[2]} == {drawn[0]}")
        with open(a.files[3]) as f:
            report = json.load(f)
        edit = next((r for r in report["reports"] if r["stage"] == "edit_features"), None)
        removed = next((c for c in (edit or {}).get("changed", []) if c["kind"] == "removed_feature_edge"), None)
        check(removed is not None and len(removed["ids"]) == 2 * (drawn[0] - drawn[1]),
              f"report: removed_feature_edge ids {None if removed is None else len(removed['ids'])} "
              f"= 2 x {drawn[0] - drawn[1]}")
        return check.finish()

    png = a.files[0]
    with open(png + ".json") as f:
        side = json.load(f)
    w, h, px = read_ppm(png, a.convert, "check_mesh")
    vx, vy, vw, vh = side["view_rect"]
    bg = side["colors"]["background"]  # 0..255

    def view_pixels():
        for y in range(vy + 30, vy + vh, 2):  # below the menu bar
            for x in range(vx, vx + vw, 2):
                i = 3 * (y * w + x)
                yield x, y, px[i], px[i + 1], px[i + 2]

    def is_background(r, g, b):
        return max(abs(r - bg[0]), abs(g - bg[1]), abs(b - bg[2])) <= 6

    mesher = side["mesher"]
    if a.what == "preview":
        check(mesher["running"] and mesher["paused"], f"mesh running and held: {mesher}")
        check(mesher["phase"] == a.phase, f"held at phase '{mesher['phase']}' (expected '{a.phase}')")
        check(mesher["preview_triangles"] > 0 and mesher["preview_revision"] > 0,
              f"live preview of {mesher['preview_triangles']} triangles")
        cx, cy = vx + vw // 2, vy + vh // 2
        model = sum(1 for x, y, r, g, b in view_pixels()
                    if abs(x - cx) < vw // 6 and abs(y - cy) < vh // 6 and not is_background(r, g, b))
        check(model > 100, f"{model} model pixels around the view centre")
    elif a.what == "colormap":
        check(side["color_mode"] == a.mode, f"colour mode {side['color_mode']} (expected {a.mode})")
        check(side.get("model") is not None and "mesh" in side["model"], "the surface is a mesher result")
        if a.mode == "deviation":
            check(side["deviation_max"] > 0, f"deviation scale {side['deviation_max']}")
        model = coloured = 0
        for x, y, r, g, b in view_pixels():
            if is_background(r, g, b):
                continue
            model += 1
            if max(r, g, b) - min(r, g, b) >= 70:
                coloured += 1
        fraction = coloured / model if model else 0.0
        check(model > 1000, f"{model} model pixels in the view")
        check(fraction >= a.min_fraction, f"{fraction:.2f} of them in ramp colours (>= {a.min_fraction})")
        if a.mode == "deviation":
            # Most vertices lie far below the largest deviation (the mean is a small share of the
            # max): the low end of the ramp (blue, cyan, green) must then be most of the picture,
            # not the red top (session 8: the attribute read the min angles, all red).
            mesh = side["model"]["mesh"]
            if mesh["max_deviation"] > 0 and mesh["mean_deviation"] < 0.1 * mesh["max_deviation"]:
                low = high = 0
                for x, y, r, g, b in view_pixels():
                    if is_background(r, g, b) or max(r, g, b) - min(r, g, b) < 70:
                        continue
                    if r > g and r > b:
                        high += 1
                    else:
                        low += 1
                check(low > high, f"{low} low-deviation (blue..green) against {high} red pixels "
                      f"(mean deviation {mesh['mean_deviation']:.3g} of max {mesh['max_deviation']:.3g})")
    else:
        fe = side["colors"]["feature_edge"]
        check(side["drawn_edges"].get("feature_edge", 0) > 0, f"{side['drawn_edges'].get('feature_edge')} feature edges drawn")
        count = sum(1 for x, y, r, g, b in view_pixels()
                    if max(abs(r - fe[0]), abs(g - fe[1]), abs(b - fe[2])) <= 40)
        check(count >= a.min_pixels, f"{count} feature-edge pixels {fe} in the view (>= {a.min_pixels}, every 2nd pixel)")
    return check.finish()



if __name__ == "__main__":
    sys.exit(main())
