#!/usr/bin/python3
"""Independent alpha shapes for test_ranging_shapely: Shapely's (GEOS) Delaunay triangulation, the
triangles with circumradius <= alpha, their unary union. For alpha = inf: Shapely's convex hull,
because GEOS's incremental triangulation (3.11, Debian 12) can miss thin triangles along the convex
hull (its enclosing "frame" is finite: libgeos/geos#719, locationtech/jts#1002); finite alphas drop
such slivers anyway (their circumradius is huge). Convex-hull vertices exclude collinear points.

usage: shapely_alpha_shape.py CASES_IN RESULTS_OUT

CASES_IN holds blocks "case NAME ALPHA" / "N" / N lines "x y" (alpha may be "inf").
RESULTS_OUT gets per case: "case NAME", "area A", "triangles KEPT" (-1 for the convex hull),
"polygons P", "holes H",
one "v x y" per distinct boundary vertex (exterior and interior rings), "end". Floats are written
with repr(), which round-trips exactly.
Exit 3 with a message when shapely or numpy cannot be imported.
"""
import sys

try:
    import numpy as np
    import shapely
    from shapely.geometry import MultiPoint
    from shapely.ops import unary_union
except ImportError as error:  # fail loudly: the C++ test reports this text
    sys.stderr.write("shapely_alpha_shape.py: cannot import shapely / numpy (%s); install the Debian packages "
                     "python3-shapely and python3-numpy for /usr/bin/python3\n" % error)
    sys.exit(3)


def delaunay_triangles(points):
    multipoint = MultiPoint(points)
    if hasattr(shapely, "delaunay_triangles"):  # Shapely 2.x
        return list(shapely.delaunay_triangles(multipoint).geoms)
    from shapely.ops import triangulate  # Shapely 1.8 (Debian 12)
    return triangulate(multipoint)


def alpha_shape(points, alpha):
    triangles = delaunay_triangles(points)
    if not triangles:
        return None, 0
    corners = np.array([np.asarray(t.exterior.coords)[:3] for t in triangles])  # (T, 3, 2)
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    ab, ac, bc = b - a, c - a, c - b
    twice_area = np.abs(ab[:, 0] * ac[:, 1] - ab[:, 1] * ac[:, 0])
    lengths = np.linalg.norm(ab, axis=1) * np.linalg.norm(bc, axis=1) * np.linalg.norm(ac, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        radius = np.where(twice_area > 0.0, lengths / (2.0 * twice_area), np.inf)
    kept = [t for t, r in zip(triangles, radius) if r <= alpha]
    if not kept:
        return None, 0
    return unary_union(kept), len(kept)


def polygons_of(geometry):
    if geometry is None or geometry.is_empty:
        return []
    if geometry.geom_type == "Polygon":
        return [geometry]
    return [g for g in geometry.geoms if g.geom_type == "Polygon" and not g.is_empty]


def main():
    if len(sys.argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    with open(sys.argv[1]) as f:
        lines = f.read().split("\n")
    out = []
    i = 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        _, name, alpha_text = lines[i].split()
        alpha = float(alpha_text)
        n = int(lines[i + 1])
        points = [tuple(float(v) for v in lines[i + 2 + k].split()) for k in range(n)]
        i += 2 + n
        if alpha == float("inf"):
            geometry, num_kept = MultiPoint(points).convex_hull, -1
        else:
            geometry, num_kept = alpha_shape(points, alpha)
        polygons = polygons_of(geometry)
        vertices = set()
        holes = 0
        for polygon in polygons:
            vertices.update(polygon.exterior.coords)
            holes += len(polygon.interiors)
            for ring in polygon.interiors:
                vertices.update(ring.coords)
        out.append("case %s" % name)
        out.append("area %r" % (geometry.area if geometry is not None else 0.0))
        out.append("triangles %d" % num_kept)
        out.append("polygons %d" % len(polygons))
        out.append("holes %d" % holes)
        out.extend("v %r %r" % (x, y) for x, y in sorted(vertices))
        out.append("end")
    with open(sys.argv[2], "w") as f:
        f.write("\n".join(out) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
