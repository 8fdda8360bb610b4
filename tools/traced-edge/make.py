#!/usr/bin/env python3
"""Writes a traced edge as an SVG polyline: 971 line segments 0.35 mm apart along a gentle wave
(15 mm amplitude, 200 mm wavelength) about 500 mm from the base, the kind of contour a camera or
a digitiser gives. docs/speed.md's speed table times a 60 s run on it:

    python3 tools/traced-edge/make.py /tmp/traced-edge.svg
    contourlab run --workpiece /tmp/traced-edge.svg --duration 60
"""
import math, sys

N = 971
points = [(170 - 340 * i / N, -500 + 15 * math.sin(2 * math.pi * (170 - 340 * i / N) / 200))
          for i in range(N + 1)]
d = "M %.4f %.4f " % points[0] + " ".join("L %.4f %.4f" % p for p in points[1:])
svg = ('<?xml version="1.0" encoding="UTF-8"?>\n'
       '<svg xmlns="http://www.w3.org/2000/svg" viewBox="-250 -620 500 200">\n'
       f'<title>traced edge, {N} segments</title>\n'
       f'<path d="{d}" fill="none" stroke="black"/>\n</svg>\n')
with open(sys.argv[1] if len(sys.argv) > 1 else "traced-edge.svg", "w") as f:
    f.write(svg)
