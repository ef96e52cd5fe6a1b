#!/usr/bin/env python3
"""check_frames.py - checks the work done per frame (--frame-log CSV + screenshot sidecars).

Asserts on work, never on wall time (timings are printed only):
  preview LOG SIDECAR      the mesher's preview was uploaded incrementally (fewer facets went to GL
                           than the previews had) and drawn a part per frame, no part larger than
                           --max-part facets, no frame uploading more than --max-frame-bytes
  upload LOG SIDECAR       the document's arrays went to GL over several frames (--min-frames), no
                           frame more than --max-frame-bytes, in --chunks surface chunks or more
  doc-parts LOG SIDECAR    a large document at rest was drawn a part per frame into a second
                           picture (sidecar doc_parts), >= --min-frames part frames, none over
                           --max-part facets, and no frame drew all --facets facets at once
  delta A.json B.json      A (an edit's arrays updated in place) gave GL at most --max-share of
                           what B (the same edit with --whole-arrays) gave it, in an update upload
                           (--deltas: how many update uploads A has had, e.g. 2 for an edit + undo)
  worker A.json            a large model's stage-input arrays and group colours (built on a worker)
                           were drawn: show_before, --groups groups, --facets facets drawn
  same-view A.png B.png    the 3D views of two screenshots (their sidecars give the view columns)
                           differ in at most --max-fraction of the pixels (--fuzz per channel)
"""
import argparse
import csv
import json
import math
import subprocess
import sys

from checks import Checks


def frames(log):
    with open(log, newline="") as f:
        return list(csv.DictReader(f))


def stats(values):
    if not values:
        return "no frames"
    v = sorted(values)
    p95 = v[max(0, math.ceil(0.95 * len(v)) - 1)]
    return "%d frames, mean %.1f ms, p95 %.1f ms, max %.1f ms, %d over 50 ms" % (
        len(v), sum(v) / len(v), p95, v[-1], sum(1 for x in v if x > 50))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["preview", "upload", "same-view", "doc-parts", "delta", "worker"])
    ap.add_argument("a")
    ap.add_argument("b", nargs="?")
    ap.add_argument("--max-part", type=int, default=65536)
    ap.add_argument("--max-frame-bytes", type=int, default=(16 << 20) + (7 << 20))
    ap.add_argument("--min-frames", type=int, default=2)
    ap.add_argument("--chunks", type=int, default=1)
    ap.add_argument("--max-fraction", type=float, default=0.002)
    ap.add_argument("--fuzz", default="3%")
    ap.add_argument("--convert", default="convert")
    ap.add_argument("--compare", default="compare")
    ap.add_argument("--facets", type=int, default=0)
    ap.add_argument("--groups", type=int, default=1)
    ap.add_argument("--max-share", type=float, default=0.25)
    ap.add_argument("--deltas", type=int, default=1, help="delta: update uploads A must have had (an undo after an edit: 2)")
    ap.add_argument("--parts", choices=["a", "none"], default="a",
                    help="same-view: which screenshot must have been drawn in parts (a), or no check (none)")
    args = ap.parse_args()
    check = Checks("check_frames")

    if args.what == "preview":
        rows = frames(args.a)
        side = json.load(open(args.b))
        m = side["mesher"]
        meshing = [r for r in rows if r["meshing"] == "1"]
        print("while meshing: " + stats([float(r["total_ms"]) for r in meshing]))
        check(m["preview_uploads"] >= 2, "%d previews shown (>= 2)" % m["preview_uploads"])
        check(0 < m["preview_facets_uploaded"] < m["preview_facets"],
              "incremental: %d of the previews' %d facets went to GL" %
              (m["preview_facets_uploaded"], m["preview_facets"]))
        log_uploaded = sum(int(r["upload_facets"]) for r in rows)
        check(log_uploaded >= m["preview_facets_uploaded"],
              "the frame log counts them too (%d)" % log_uploaded)
        parts = [int(r["part_facets"]) for r in rows if int(r["part_facets"]) > 0]
        check(m["part_frames"] >= 2 and len(parts) >= 2,
              "the preview was drawn a part per frame (%d frames)" % len(parts))
        check(max(parts, default=0) <= args.max_part and m["max_part_facets"] <= args.max_part,
              "no part over %d facets (largest %d)" % (args.max_part, max(parts, default=0)))
        # Some part continued a picture (it did not start from facet 0): drawn_facets > part.
        cont = [r for r in rows if int(r["part_facets"]) > 0 and int(r["drawn_facets"]) > int(r["part_facets"])]
        check(len(cont) >= 1, "%d parts were drawn on top of the kept picture" % len(cont))
        big = max((int(r["upload_bytes"]) for r in rows), default=0)
        check(big <= args.max_frame_bytes, "no frame uploaded more than %d bytes (most %d)" %
              (args.max_frame_bytes, big))
    elif args.what == "upload":
        rows = frames(args.a)
        side = json.load(open(args.b))
        u = side["upload"]
        up = [r for r in rows if int(r["upload_bytes"]) > 0]
        print("upload frames: " + stats([float(r["total_ms"]) for r in up]))
        check(u["pending_bytes"] == 0, "the upload finished")
        check(u["last_frames"] >= args.min_frames, "it took %d frames (>= %d)" % (u["last_frames"], args.min_frames))
        check(u["max_frame_bytes"] <= args.max_frame_bytes,
              "no frame gave GL more than %d bytes (most %d of %d)" % (args.max_frame_bytes, u["max_frame_bytes"],
                                                                       u["last_bytes"]))
        check(max((int(r["upload_bytes"]) for r in rows), default=0) <= args.max_frame_bytes,
              "the frame log agrees")
        check(u["chunks"] >= args.chunks, "%d surface chunks (>= %d)" % (u["chunks"], args.chunks))
        check(side["drawn_facets"] > 0, "the screenshot drew the model (%d facets)" % side["drawn_facets"])
    elif args.what == "doc-parts":
        rows = frames(args.a)
        side = json.load(open(args.b))
        d = side["doc_parts"]
        parts = [r for r in rows if int(r["part_facets"]) > 0]
        print("part frames: " + stats([float(r["total_ms"]) for r in parts]))
        print("all frames after the upload: " +
              stats([float(r["total_ms"]) for r in rows if r["upload_pending"] == "0" and int(r["upload_bytes"]) == 0]))
        check(d["pictures"] >= 1, "%d pictures completed in parts" % d["pictures"])
        check(len(parts) >= args.min_frames and d["part_frames"] >= args.min_frames,
              "%d frames drew a part (>= %d)" % (len(parts), args.min_frames))
        check(max((int(r["part_facets"]) for r in parts), default=0) <= args.max_part,
              "no part over %d facets (largest %d)" % (args.max_part, max((int(r["part_facets"]) for r in parts), default=0)))
        whole = [r for r in rows if r["scene_drawn"] == "1" and int(r["part_facets"]) == 0 and
                 int(r["drawn_facets"]) >= args.facets]
        check(args.facets > 0 and not whole, "no frame drew all %d facets at once (%d did)" % (args.facets, len(whole)))
        check(side["drawn_facets"] >= args.facets, "the screenshot has all facets (%d)" % side["drawn_facets"])
    elif args.what == "worker":
        side = json.load(open(args.a))
        check(side["show_before"] is True, "the stage's input was drawn")
        check(side["groups"]["count"] == args.groups, "%d groups coloured (%d)" % (side["groups"]["count"], args.groups))
        check(side["drawn_facets"] >= args.facets, "%d facets drawn (>= %d)" % (side["drawn_facets"], args.facets))
    elif args.what == "delta":
        a = json.load(open(args.a))["upload"]
        b = json.load(open(args.b))["upload"]
        print("edit upload: %d bytes in %d frames (update) vs %d bytes in %d frames (whole)" %
              (a["last_bytes"], a["last_frames"], b["last_bytes"], b["last_frames"]))
        check(a["delta_uploads"] >= args.deltas, "%d update uploads (>= %d)" % (a["delta_uploads"], args.deltas))
        check(b["delta_uploads"] == 0, "none with --whole-arrays (%d)" % b["delta_uploads"])
        check(0 < a["last_bytes"] <= args.max_share * b["last_bytes"],
              "the update gave GL %d bytes, at most %.0f %% of %d" % (a["last_bytes"], 100 * args.max_share,
                                                                    b["last_bytes"]))
    else:
        import os
        import tempfile
        crops = []
        for png in (args.a, args.b):
            side = json.load(open(png + ".json"))
            vr = side["view_rect"]
            crops.append((vr[0], vr[2], vr[3], side))
        x, w, h, sa = crops[0]
        check(crops[1][:3] == (x, w, h), "same view rectangle %s" % ((x, w, h),))
        if args.parts == "a":
            check(sa.get("scene_parts") is True, "%s was drawn a part per frame" % args.a)
            check(crops[1][3].get("scene_parts") is False, "%s was drawn whole" % args.b)
        with tempfile.TemporaryDirectory() as tmp:
            cut = []
            for i, png in enumerate((args.a, args.b)):
                path = os.path.join(tmp, "%d.png" % i)
                subprocess.run([args.convert, png, "-crop", "%dx%d+%d+0" % (w, h, x), "+repage", path], check=True)
                cut.append(path)
            out = subprocess.run([args.compare, "-metric", "AE", "-fuzz", args.fuzz, cut[0], cut[1], "null:"],
                                 capture_output=True, text=True)
        words = out.stderr.split()
        differ = float(words[0]) if words else float("inf")
        check(differ <= args.max_fraction * w * h,
              "%d of %d view pixels differ (at most %.2f %%)" % (differ, w * h, 100 * args.max_fraction))
    return check.finish()


if __name__ == "__main__":
    sys.exit(main())
