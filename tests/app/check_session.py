#!/usr/bin/env python3
"""Checks the results of a scripted viewer session (tests/app/CMakeLists.txt).

  check_session.py stats FILE [--meshstats PY] [--si] [--expect KEY=VALUE ...]
      runs `meshstats.py stats FILE --no-si` (with --si: self-intersections counted) and compares the named fields of its JSON
  check_session.py same-facets A B [--meshstats PY]
      the two files hold the same facet set (meshstats facethash: order-independent)
  check_session.py selection PNG [--min-pixels N] [--expect-selected N] [--convert CONVERT]
      the screenshot's sidecar reports N selected facets and the selection colour shows in the view
  check_session.py orbit PNG --facets N --frames F [--coarse | --full]
      the sidecar's last `orbit` turned F frames drawing fewer than N/2 facets (--coarse: the
      coarse stand-in) or all N (--full); the screenshot itself (the camera at rest) drew all N
  check_session.py browser PNG [--visible | --closed] [--dir-suffix D] [--name N]
                   [--manifest MANIFEST.json --model FILE]
      the sidecar's File -> Open browser state (shown or not, its folder ends with D, its name
      field is N); with --model: the loaded model is FILE (path ends with it) with the facet
      count MANIFEST gives it, and all of them were drawn
Exit 0 if every check passes, 1 otherwise.
"""
import argparse
import json
import subprocess
import sys

from checks import Checks, read_ppm


def meshstats(args, tool, python):
    out = subprocess.run([python, tool] + args, check=True, capture_output=True, text=True).stdout
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["stats", "same-facets", "selection", "orbit", "browser"])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--meshstats", default="meshstats.py")
    ap.add_argument("--python", default=sys.executable, help="python with numpy, for meshstats")
    ap.add_argument("--expect", action="append", default=[])
    ap.add_argument("--si", action="store_true", help="stats: count self-intersections too")
    ap.add_argument("--min-pixels", type=int, default=20)
    ap.add_argument("--expect-selected", type=int)
    ap.add_argument("--convert", default="convert")
    ap.add_argument("--facets", type=int)
    ap.add_argument("--frames", type=int)
    ap.add_argument("--coarse", action="store_true")
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--visible", action="store_true")
    ap.add_argument("--closed", action="store_true")
    ap.add_argument("--dir-suffix")
    ap.add_argument("--name")
    ap.add_argument("--manifest")
    ap.add_argument("--model")
    a = ap.parse_args()
    check = Checks("check_session")

    if a.what == "stats":
        stats = json.loads(meshstats(["stats", a.files[0]] + ([] if a.si else ["--no-si"]), a.meshstats, a.python))
        for e in a.expect:
            key, value = e.split("=", 1)
            check(str(stats.get(key)) == value, f"{key} = {stats.get(key)} (expected {value})")
    elif a.what == "orbit":
        with open(a.files[0] + ".json") as f:
            side = json.load(f)
        orbit = side["orbit"]
        check(orbit["frames"] == a.frames, f"{orbit['frames']} orbit frames (expected {a.frames})")
        drawn = orbit["drawn_facets"]
        if a.coarse:
            check(0 < drawn < a.facets // 2, f"{drawn} facets drawn while turning (coarse: 0 < n < {a.facets // 2})")
        if a.full:
            check(drawn == a.facets, f"{drawn} facets drawn while turning (expected all {a.facets})")
        check(side["drawn_facets"] == a.facets, f"{side['drawn_facets']} facets in the picture at rest (expected {a.facets})")
        print(f"info orbit frames: mean {orbit['frame_mean_ms']:.1f} ms, p95 {orbit['frame_p95_ms']:.1f} ms, "
              f"max {orbit['frame_max_ms']:.1f} ms")
    elif a.what == "browser":
        with open(a.files[0] + ".json") as f:
            side = json.load(f)
        browser = side["browser"]
        if a.visible or a.closed:
            check(browser["visible"] == a.visible, f"browser visible = {browser['visible']} (expected {a.visible})")
        if a.dir_suffix is not None:
            check(browser["dir"].rstrip("/").endswith(a.dir_suffix),
                  f"browser folder {browser['dir']} (expected .../{a.dir_suffix})")
        if a.name is not None:
            check(browser["name"] == a.name, f"browser name field '{browser['name']}' (expected '{a.name}')")
        if a.model:
            with open(a.manifest) as f:
                entry = next(e for e in json.load(f) if e["file"] == a.model)
            facets = entry["stats"]["facets"]
            model = side["model"]
            check(model is not None and model["path"].endswith("/" + a.model),
                  f"loaded {model and model['path']} (expected .../{a.model})")
            if model is not None:
                check(model["facets"] == facets, f"{model['facets']} facets loaded (MANIFEST: {facets})")
            check(side["drawn_facets"] == facets, f"{side['drawn_facets']} facets drawn (expected {facets})")
    elif a.what == "same-facets":
        out = meshstats(["facethash"] + a.files[:2], a.meshstats, a.python).split()
        hashes = out[0::2]
        check(len(hashes) == 2 and hashes[0] == hashes[1], f"same facet set: {' '.join(hashes)}")
    else:
        png = a.files[0]
        with open(png + ".json") as f:
            side = json.load(f)
        if a.expect_selected is not None:
            check(side["selected_facets"] == a.expect_selected,
                  f"{side['selected_facets']} selected facets (expected {a.expect_selected})")
        w, h, px = read_ppm(png, a.convert, "check_session")
        vx, vy, vw, vh = side["view_rect"]
        sel = side["colors"]["selection"]
        count = 0
        for y in range(vy, vy + vh):
            for x in range(vx, vx + vw):
                i = 3 * (y * w + x)
                # Shaded, so the hue matters more than the value: blue clearly above red and green.
                r, g, b = px[i], px[i + 1], px[i + 2]
                if b > 120 and b > r + 60 and b > g + 60 and abs(r - g) < 60:
                    count += 1
        check(count >= a.min_pixels, f"{count} selection-coloured pixels {sel} in the view (>= {a.min_pixels})")
    return check.finish()


if __name__ == "__main__":
    sys.exit(main())
