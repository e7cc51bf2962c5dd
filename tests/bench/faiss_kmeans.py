#!/usr/bin/env python3
"""faiss side of tests/bench/bench_kmeans.cpp: k-means with the reference's faiss settings
(reference-method.md 4.3: 20 iterations, random init, no subsampling, 1 redo, exact L2) on a
float32 .npy file; prints one JSON line {"faiss_s": train seconds, "faiss_cpu_s": process CPU seconds,
"obj": final objective}.

usage: faiss_kmeans.py DATA.npy K [ITERATIONS] [THREADS]
"""
import json
import sys
import time

import numpy as np

try:
    import faiss
except ImportError as e:  # the bench reports faiss_s null
    print(json.dumps({"error": "faiss not importable: %s" % e}))
    sys.exit(0)


def main():
    path, k = sys.argv[1], int(sys.argv[2])
    iterations = int(sys.argv[3]) if len(sys.argv) > 3 else 20
    threads = int(sys.argv[4]) if len(sys.argv) > 4 else 2
    x = np.ascontiguousarray(np.load(path), dtype=np.float32)
    n, d = x.shape
    faiss.omp_set_num_threads(threads)
    clus = faiss.Clustering(d, k)
    clus.niter = iterations
    clus.nredo = 1
    clus.max_points_per_centroid = 10 ** 7
    clus.min_points_per_centroid = 1
    clus.spherical = False
    clus.verbose = False
    clus.seed = 1234
    index = faiss.IndexFlatL2(d)
    start, cpu = time.perf_counter(), time.process_time()
    clus.train(x, index)
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    stats = clus.iteration_stats
    obj = stats.at(stats.size() - 1).obj if stats.size() else None
    print(json.dumps({"faiss_s": seconds, "faiss_cpu_s": cpu, "obj": obj, "n": n, "d": d, "k": k,
                      "threads": faiss.omp_get_max_threads()}))


if __name__ == "__main__":
    main()
