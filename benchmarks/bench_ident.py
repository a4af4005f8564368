"""Benchmark of tuken.ident (run: .venv/bin/python benchmarks/bench_ident.py).

1. The one-shot search over both step records of Section 6.1 (throttle and speed
   reference; 6 models x 30 delays x 2 records), for each method.
2. The Poisson filter chain on a 500-sample record: the naive per-sample loop
   (streaming class) versus the vectorised path.
3. The default delay search of ``identify`` on a 6000-sample PRBS record (h = 0.05 s, the
   default grid 0 .. T/4 = 75 s, searched coarse to fine): target under 2 s (one BLAS thread,
   quiet machine).
"""
import time

import numpy as np

from tuken.ident import identify, identify_step, pmf_moments, pmf_moments_loop, simulate, step_record

# Records synthesised from the printed case-5 models of Tables 6.1 and 6.3 (inputs only).
THROTTLE = step_record([4.73, 7.00], [1, 4.16, 8.24, 5.18], 0.38, 100.0, noise_std=1.0, seed=1)
SPEED = step_record([5.32, 2.89], [1, 3.49, 8.18, 3.23], 0.40, 100.0, noise_std=1.0, seed=2)


def timeit(fn, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    print("one-shot search, both records (6 models x 30 delays x 2 records):")
    for method in ("pmf-1991", "pmf", "srivc"):
        t = timeit(lambda: [identify_step(r, 100.0, method=method) for r in (THROTTLE, SPEED)], repeat=2)
        print(f"  {method:9s} {t:7.3f} s")
    x = np.random.default_rng(0).normal(size=500).cumsum()
    t_loop = timeit(lambda: pmf_moments_loop(x, 0.02, 1.0, 3, "zoh"), repeat=5)
    t_vec = timeit(lambda: pmf_moments(x, 0.02, 1.0, 3, "zoh"), repeat=20)
    print("Poisson chain, 500 samples, 4 moments:")
    print(f"  per-sample loop {1e3 * t_loop:8.3f} ms")
    print(f"  vectorised      {1e3 * t_vec:8.3f} ms   (x{t_loop / t_vec:.0f})")
    rng = np.random.default_rng(0)
    u = np.repeat(rng.choice([-1.0, 1.0], 1501), 4)[:6000]
    y0 = simulate([1.5, 3.0], [1.0, 1.2, 4.0], 0.05, u, 7.3)
    y = y0 + rng.normal(0, np.std(y0) / 5.6, u.size)
    t = timeit(lambda: identify(u, y, 0.05, structure=(2, 1), delay_s="search", warn=False), repeat=2)
    print("identify, 6000 samples, default delay grid (1501 delays), structure (2, 1):")
    print(f"  {t:7.3f} s   (target < 2 s)")


if __name__ == "__main__":
    main()
