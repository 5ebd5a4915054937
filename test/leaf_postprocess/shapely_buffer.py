#!/usr/bin/python3
"""Independent reference for test_leaf_postprocess_shapely: Shapely (GEOS) buffers and closings.

usage: shapely_buffer.py CASES_IN RESULTS_OUT

CASES_IN holds blocks "case NAME RADIUS K" followed by K polygons, each "N" then N lines "x y".
RESULTS_OUT gets per case "case NAME", "buffer A" (the area of the union of the polygons' buffers by
RADIUS, round joins, 256 segments per quarter circle), "closing A" (the area of
union(polygons) ∪ (union of buffers).buffer(-RADIUS)), "parts P" (the polygons of the union of
buffers: 1 when the expanded contours overlap), "end". Floats with repr() (exact round trip).
Exit 3 with a message when shapely cannot be imported.
"""
import sys

try:
    from shapely.geometry import Polygon
    from shapely.ops import unary_union
except ImportError as error:  # fail loudly: the C++ test reports this text
    sys.stderr.write("shapely_buffer.py: cannot import shapely (%s); install the Debian package python3-shapely "
                     "for /usr/bin/python3\n" % error)
    sys.exit(3)

RESOLUTION = 256  # segments per quarter circle: sagitta r (1 - cos(pi / 1024)) ~ 5e-6 r


def main():
    if len(sys.argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    with open(sys.argv[1]) as f:
        lines = [line for line in f.read().split("\n") if line.strip()]
    out = []
    i = 0
    while i < len(lines):
        _, name, radius_text, count_text = lines[i].split()
        radius = float(radius_text)
        i += 1
        polygons = []
        for _ in range(int(count_text)):
            n = int(lines[i])
            polygons.append(Polygon([tuple(float(v) for v in lines[i + 1 + k].split()) for k in range(n)]))
            i += 1 + n
        buffers = unary_union([p.buffer(radius, resolution=RESOLUTION) for p in polygons])
        closing = unary_union([unary_union(polygons), buffers.buffer(-radius, resolution=RESOLUTION)])
        out.append("case %s" % name)
        out.append("buffer %r" % buffers.area)
        out.append("closing %r" % closing.area)
        out.append("parts %d" % (1 if buffers.geom_type == "Polygon" else len(buffers.geoms)))
        out.append("end")
    with open(sys.argv[2], "w") as f:
        f.write("\n".join(out) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
