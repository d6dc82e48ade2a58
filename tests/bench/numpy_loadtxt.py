#!/usr/bin/env python3
"""Times numpy.loadtxt on the benchmark's 1,000,000-row dyno log, for comparison with
`bench --benchmark_filter=Load` (run that first: it writes the file). Needs python3-numpy."""
import sys
import tempfile
import time
from pathlib import Path

import numpy

path = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.gettempdir()) / "mvemcal_bench_1M_rows_v3.csv"
best = float("inf")
for _ in range(3):
    start = time.perf_counter()
    data = numpy.loadtxt(path, delimiter=",", skiprows=2)
    best = min(best, time.perf_counter() - start)
print(f"numpy {numpy.__version__} loadtxt: {data.shape[0]} rows x {data.shape[1]} columns, best of 3: {best:.3f} s")
