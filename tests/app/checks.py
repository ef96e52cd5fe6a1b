"""Shared pieces of the viewer test checkers (check_*.py): the pass/fail list they print and
exit with, and the screenshot reader."""
import re
import subprocess
import sys


class Checks:
    """Prints each check as "ok   ..." or "FAIL ..."; finish() says how many failed and gives
    the exit code."""

    def __init__(self, name):
        self.name = name
        self.failures = []

    def __call__(self, ok, what):
        print(("ok   " if ok else "FAIL ") + what)
        if not ok:
            self.failures.append(what)

    def finish(self, about=""):
        if self.failures:
            print(f"{self.name}: {len(self.failures)} check(s) failed{about}", file=sys.stderr)
            return 1
        return 0


def read_ppm(png, convert, name="check"):
    """(width, height, RGB bytes) of a PNG, through ImageMagick's convert."""
    data = subprocess.run([convert, png, "-depth", "8", "ppm:-"], check=True, capture_output=True).stdout
    m = re.match(rb"P6\s+(\d+)\s+(\d+)\s+(\d+)\s", data)
    if not m or int(m.group(3)) != 255:
        sys.exit(f"{name}: {png}: unexpected PPM header from convert")
    w, h = int(m.group(1)), int(m.group(2))
    pixels = data[m.end():]
    if len(pixels) != 3 * w * h:
        sys.exit(f"{name}: {png}: {len(pixels)} bytes of pixels, expected {3 * w * h}")
    return w, h, pixels
