#!/usr/bin/python3
"""Independent DBSCAN for test_dbscan_sklearn and bench_stalks: scikit-learn's sklearn.cluster.DBSCAN
with algorithm="kd_tree" (its radius query compares the squared distance, summed over the coordinates
in order, with eps * eps; "brute" would go through euclidean_distances' x^2 - 2xy + y^2 form, which
rounds differently at ties).

usage: sklearn_dbscan.py CASES_IN RESULTS_OUT
       sklearn_dbscan.py --time POINTS_FILE DIM EPS MIN_POINTS REPEATS   (benchmark mode, see below)

CASES_IN holds blocks "case NAME DIM EPS MIN_POINTS" / "N" / N lines of DIM coordinates (repr()
floats, read back exactly). RESULTS_OUT gets per case: "case NAME", "labels L0 L1 ...",
"core I0 I1 ..." (core_sample_indices_), "end".
--time: clusters the points of POINTS_FILE (lines of DIM floats) REPEATS times and prints
"seconds_per_call S" (time.perf_counter around fit only, best of the repeats) and "clusters K".
Exit 3 with a message when numpy or scikit-learn cannot be imported.
"""
import sys

try:
    import numpy as np
    from sklearn.cluster import DBSCAN
except ImportError as error:  # fail loudly: the C++ side reports this text
    sys.stderr.write("sklearn_dbscan.py: cannot import numpy / scikit-learn (%s); install the Debian packages "
                     "python3-sklearn and python3-numpy for /usr/bin/python3\n" % error)
    sys.exit(3)


def fit(points, eps, min_points):
    return DBSCAN(eps=eps, min_samples=min_points, algorithm="kd_tree", metric="euclidean").fit(points)


def run_cases(cases_in, results_out):
    with open(cases_in) as f:
        words = f.read().split()
    pos = 0
    out = []
    while pos < len(words):
        assert words[pos] == "case", words[pos]
        name, dim, eps, min_points = words[pos + 1], int(words[pos + 2]), float(words[pos + 3]), int(words[pos + 4])
        n = int(words[pos + 5])
        pos += 6
        values = np.array([float(w) for w in words[pos:pos + n * dim]], dtype=np.float64).reshape(n, dim)
        pos += n * dim
        model = fit(values, eps, min_points)
        out.append("case %s" % name)
        out.append("labels " + " ".join(str(int(v)) for v in model.labels_))
        out.append("core " + " ".join(str(int(v)) for v in model.core_sample_indices_))
        out.append("end")
    with open(results_out, "w") as f:
        f.write("\n".join(out) + "\n")


def time_mode(points_file, dim, eps, min_points, repeats):
    import time
    values = np.loadtxt(points_file, dtype=np.float64).reshape(-1, dim)
    best = float("inf")
    model = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        model = fit(values, eps, min_points)
        best = min(best, time.perf_counter() - t0)
    print("seconds_per_call %.9f" % best)
    print("clusters %d" % (int(model.labels_.max()) + 1))


if __name__ == "__main__":
    if len(sys.argv) == 7 and sys.argv[1] == "--time":
        time_mode(sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6]))
    elif len(sys.argv) == 3:
        run_cases(sys.argv[1], sys.argv[2])
    else:
        sys.stderr.write(__doc__)
        sys.exit(2)
