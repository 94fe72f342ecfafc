"""Stepping speed: ours, a scipy.sparse CSR loop and a plain numpy loop, n = 21 ... 321.

Run:  python benchmarks/stepping.py [--quick] [--tiny --out-dir FOLDER]
One process, one run. For each n (the paper's case: h/dx = 1.28, ghosts; dt = 0.1 dx^2 / alpha, well
inside the stability limit) every path takes the same number of forward-Euler steps on the same
operator, from T = Ti:
  ours       sphstudy's Euler loop (``integrators.integrate``, numba), one thread, then two
  scipy      u = u + dt * (A @ u + b) with A a scipy.sparse CSR matrix
  numpy      the same with a padded neighbour table, u = u + dt * (einsum(w, u[nbr]) + b)
and ours and scipy again on jittered particles (jitter 0.2: no shared stencil, our plain CSR path).
Prints time per step, ratios, particle-neighbour updates per second, the product's share of the
machine's measured copy bandwidth and one-core dgemm flop rate, the exponent of time per step
against N and the operator's memory per particle. Draws results/benchmarks/stepping_scaling.png
and writes what it prints to docs/measured/stepping.md (docs/measured/stepping_quick.md with --quick).
--tiny: n = 11, 21, 41, 20 steps, one repeat, small arrays for the machine's rates, the figure in
--out-dir.
"""
import argparse
import os
import platform
import subprocess
import sys
import time

import numba
import numpy as np
from numba import njit

import record  # the sibling module (this folder is on sys.path when run)
import sphstudy
from sphstudy.sph import spmv
from sphstudy.stepping.integrators import integrate, warm_up
from sphstudy.running.fixed_problem import build

SIZES = (21, 41, 81, 161, 321)
LARGE = 81  # the exponent is also fitted from here on
FIGURE = os.path.join("results", "benchmarks", "stepping_scaling.png")


def best_of(repeats, fn):
    """Shortest wall time of ``repeats`` calls (s): the VM shares its cores, the minimum is the
    least disturbed."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


@njit(cache=True)
def _copies(a, b, times):
    """Copy a to b and back, ``times`` times each (the STREAM copy kernel)."""
    for _ in range(times):
        for i in range(a.size):
            b[i] = a[i]
        for i in range(a.size):
            a[i] = b[i]


def copy_bandwidth(n_doubles):
    """Measured copy bandwidth (bytes/s, read + write) for two arrays of ``n_doubles``."""
    a, b = np.ones(n_doubles), np.zeros(n_doubles)
    times = max(1, int(2e7 // n_doubles))
    _copies(a, b, 1)
    return 2 * times * 16 * n_doubles / best_of(20, lambda: _copies(a, b, times))


def dgemm_rate(size=2000):
    """Measured one-core flop rate (flop/s) of OpenBLAS dgemm of two ``size`` x ``size`` matrices, in
    a child process so that its thread count can be pinned to one."""
    script = ("import time, numpy as np\n"
              f"a = np.random.rand({size}, {size}); a @ a\n"
              "t = min((lambda s: (a @ a, time.perf_counter() - s)[1])(time.perf_counter()) "
              "for _ in range(5))\n"
              f"print(2 * {size}**3 / t)\n")
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True,
                            check=True)
    return float(result.stdout)


@njit(cache=True)
def _products(parts, b, u, f, times):
    """``times`` products f = A u + b: the product's share of a step."""
    for _ in range(times):
        spmv.apply(parts, b, u, f)


def neighbour_table(A):
    """A as a padded neighbour table (columns, weights), shape (N, most entries per row): padding
    points at the row itself with weight zero."""
    n = A.shape[0]
    counts = np.diff(A.indptr)
    rows = np.repeat(np.arange(n), counts)
    slot = np.arange(A.nnz) - A.indptr[rows]
    columns = np.repeat(np.arange(n)[:, None], counts.max(), axis=1)
    weights = np.zeros(columns.shape)
    columns[rows, slot] = A.indices
    weights[rows, slot] = A.data
    return columns, weights


def plan_bytes(parts):
    """Bytes of the arrays in a ``spmv.plan``."""
    return sum(p.nbytes for p in parts if isinstance(p, np.ndarray))


def euler_loops(op, u0, dt, steps):
    """Our Euler stepping and the scipy loop on operator ``op``; each returns the final state."""

    def ours():
        return integrate("euler", op, u0, dt, [steps]).states[-1]

    def scipy_loop():
        u = u0.copy()
        for _ in range(steps):
            u = u + dt * (op.A @ u + op.b)
        return u

    return ours, scipy_loop


def measure_size(n, steps, repeats, two_threads):
    """Times per step (s) of every path at lattice size n, and the facts to rate them by."""
    case = sphstudy.Case(n=n)
    op = build(case)[2]
    A, b = op.A, op.b
    N = A.shape[0]
    dt = 0.1 * case.dx**2 / case.alpha
    u0 = np.full(N, case.Ti)
    columns, weights = neighbour_table(A)
    ours, scipy_loop = euler_loops(op, u0, dt, steps)

    def numpy_loop():
        u = u0.copy()
        for _ in range(steps):
            u = u + dt * (np.einsum("ij,ij->i", weights, u[columns]) + b)
        return u

    row = {"n": n, "N": N, "nnz": A.nnz, "steps": steps}
    numba.set_num_threads(1)
    warm_up("euler", op, u0, dt)
    row["ours"] = best_of(repeats, ours) / steps
    f = np.empty(N)
    _products(op.parts, b, u0, f, 1)
    row["product"] = best_of(repeats, lambda: _products(op.parts, b, u0, f, steps)) / steps
    if two_threads:
        numba.set_num_threads(2)
        row["ours_2"] = best_of(repeats, ours) / steps
        row["product_2"] = best_of(repeats, lambda: _products(op.parts, b, u0, f, steps)) / steps
        numba.set_num_threads(1)
    row["scipy"] = best_of(repeats, scipy_loop) / steps
    row["numpy"] = best_of(max(1, repeats // 2), numpy_loop) / steps  # the slowest: fewer repeats
    reference = scipy_loop()
    row["difference"] = max(np.abs(ours() - reference).max(), np.abs(numpy_loop() - reference).max())
    jittered = build(sphstudy.Case(n=n, jitter=0.2))[2]
    ours_jittered, scipy_jittered = euler_loops(jittered, u0, dt, steps)
    warm_up("euler", jittered, u0, dt)
    row["jittered_nnz"] = jittered.A.nnz
    row["ours_jittered"] = best_of(repeats, ours_jittered) / steps
    row["scipy_jittered"] = best_of(repeats, scipy_jittered) / steps
    first, last, rows, indices = op.parts.first, op.parts.last, op.parts.rows, op.parts.indices
    # The product's compulsory traffic: read u and b, write f once each, plus the CSR correction
    # (value, column) and its rows (row, pointer); the stencil's shifted reads of u hit cache.
    row["product_bytes"] = 24 * N + 12 * indices.size + 16 * rows.size
    row["stencil_rows"] = last - first
    row["correction_nnz"] = indices.size
    row["bytes_per_particle"] = {
        "ours": (plan_bytes(op.parts) + b.nbytes) / N,
        "scipy": (A.data.nbytes + A.indices.nbytes + A.indptr.nbytes + b.nbytes) / N,
        "numpy": (columns.nbytes + weights.nbytes + b.nbytes) / N,
    }
    row["copy_bandwidth"] = copy_bandwidth(N)
    return row


def exponent(rows, key, smallest=0):
    """Slope of log(time per step) against log(N) over the rows with n >= smallest."""
    chosen = [r for r in rows if r["n"] >= smallest and key in r]
    return np.polyfit(np.log([r["N"] for r in chosen]), np.log([r[key] for r in chosen]), 1)[0]


def report(rows, peak_flops, dram, two_threads, large=LARGE):
    us = 1e6
    print(f"\n{'n':>4} {'N':>7} {'steps':>5} | time per step (us): {'ours':>8} {'product':>8} "
          f"{'scipy':>8} {'numpy':>9} | ours/scipy ours/numpy | updates/s: {'ours':>7} {'scipy':>7} "
          f"{'numpy':>7}")
    for r in rows:
        print(f"{r['n']:>4} {r['N']:>7} {r['steps']:>5} | {'':>20}{r['ours'] * us:>8.2f} "
              f"{r['product'] * us:>8.2f} {r['scipy'] * us:>8.2f} {r['numpy'] * us:>9.1f} | "
              f"{r['ours'] / r['scipy']:>10.3f} {r['ours'] / r['numpy']:>10.4f} | {'':>10}"
              f"{r['nnz'] / r['ours']:>7.2e} {r['nnz'] / r['scipy']:>7.2e} {r['nnz'] / r['numpy']:>7.2e}")
    if two_threads:
        print(f"\ntwo numba threads:\n{'n':>4} | {'ours':>8} {'product':>8} (us per step) | speed-up "
              f"of the step, of the product | ours/scipy")
        for r in rows:
            print(f"{r['n']:>4} | {r['ours_2'] * us:>8.2f} {r['product_2'] * us:>8.2f} | "
                  f"{r['ours'] / r['ours_2']:>13.2f} {r['product'] / r['product_2']:>14.2f} | "
                  f"{r['ours_2'] / r['scipy']:>10.3f}")
    print(f"\njittered particles (jitter 0.2, no shared stencil: our plain CSR path):\n{'n':>4} | "
          f"{'ours':>8} {'scipy':>8} (us per step) | ours/scipy | ns per nonzero: ours  scipy")
    for r in rows:
        print(f"{r['n']:>4} | {r['ours_jittered'] * us:>8.2f} {r['scipy_jittered'] * us:>8.2f} | "
              f"{r['ours_jittered'] / r['scipy_jittered']:>10.3f} | {'':>15}"
              f"{r['ours_jittered'] / r['jittered_nnz'] * 1e9:>5.2f} "
              f"{r['scipy_jittered'] / r['jittered_nnz'] * 1e9:>6.2f}")
    print(f"\nthe product against the machine (one thread): measured copy bandwidth of two arrays of "
          f"N doubles (numba loop; two {dram[1] / 2**20:g} MB arrays: {dram[0] / 1e9:.1f} GB/s) and one-core dgemm "
          f"{peak_flops / 1e9:.1f} Gflop/s")
    print(f"{'n':>4} | stencil rows  correction nnz | bytes/product  GB/s  copy GB/s  share | useful "
          f"Gflop/s  of dgemm")
    for r in rows:
        bandwidth = r["product_bytes"] / r["product"]
        flops = 2 * r["nnz"] / r["product"]
        print(f"{r['n']:>4} | {r['stencil_rows']:>12} {r['correction_nnz']:>14} | "
              f"{r['product_bytes']:>13.3g} {bandwidth / 1e9:>5.1f} {r['copy_bandwidth'] / 1e9:>10.0f} "
              f"{bandwidth / r['copy_bandwidth']:>6.0%} | "
              f"{flops / 1e9:>14.2f} {flops / peak_flops:>9.1%}")
    keys = ["ours", "product", "scipy", "numpy"] + (["ours_2"] if two_threads else [])
    print("\nexponent of time per step against N: "
          + ", ".join(f"{k} {exponent(rows, k):.2f} (n >= {large}: {exponent(rows, k, large):.2f})" for k in keys))
    largest = rows[-1]["bytes_per_particle"]
    print(f"operator memory per particle at n = {rows[-1]['n']} (arrays of the product, b included): "
          + ", ".join(f"{k} {v:.0f} B" for k, v in largest.items()))
    print(f"largest difference from the scipy loop: {max(r['difference'] for r in rows):.2e} degC")


def figure(rows, two_threads, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    N = np.array([r["N"] for r in rows])
    labels = {"ours": "ours (numba Euler step)", "product": "ours, product A u + b alone",
              "scipy": "scipy.sparse CSR loop", "numpy": "numpy neighbour-table loop",
              "ours_jittered": "ours, jittered particles (plain CSR)",
              "scipy_jittered": "scipy, jittered particles"}
    if two_threads:
        labels["ours_2"] = "ours, 2 threads"
    fig, ax = plt.subplots(figsize=(6.5, 5))
    for key, label in labels.items():
        ax.loglog(N, [r[key] * 1e6 for r in rows], "o--" if "jittered" in key else "o-", label=label)
    ax.loglog(N, rows[-1]["scipy"] * 1e6 * N / N[-1], "k:", label="slope 1 (cost linear in N)")
    ax.set_xlabel("interior particles N")
    ax.set_ylabel("time per Euler step (us)")
    ax.set_title("Cost of an Euler step against N (h/dx = 1.28, ghosts)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fig.savefig(path, dpi=150, bbox_inches="tight")
    print(f"figure: {path}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="a tenth of the steps, fewer repeats")
    p.add_argument("--steps", type=int, default=2000, help="Euler steps for n <= 161 (default 2000)")
    p.add_argument("--steps-largest", type=int, default=400, help="Euler steps for n = 321")
    p.add_argument("--repeats", type=int, default=5, help="best of (default 5)")
    p.add_argument("--figure", default=None, help=f"the figure's path (default {FIGURE}; --tiny: in --out-dir)")
    record.add_options(p)
    args = record.parse(p, argv)
    if args.quick:
        args.steps, args.steps_largest, args.repeats = args.steps // 10, args.steps_largest // 10, 2
    if args.figure is None:
        args.figure = os.path.join(args.out_dir, os.path.basename(FIGURE)) if args.tiny else FIGURE
    with record.recorded("stepping_quick" if args.quick else "stepping", args.out_dir, __file__, argv):
        # tiny: sizes, their steps, the exponent's start, dgemm's matrix, the copied arrays' doubles
        measure(args, *(((11, 21, 41), 20, 20, 21, 200, 2**16) if args.tiny
                        else (SIZES, args.steps, args.steps_largest, LARGE, 2000, 2**26)))


def measure(args, sizes, steps, steps_largest, large, dgemm_size, dram_doubles):
    """Measure, print and draw: every path at ``sizes`` (``steps_largest`` steps at the largest)."""
    repeats = 1 if args.tiny else args.repeats
    two_threads = numba.config.NUMBA_NUM_THREADS >= 2
    print(f"machine: {platform.machine()} {platform.processor() or ''}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}, numba {numba.__version__} ({numba.config.NUMBA_NUM_THREADS} "
          f"threads available), numpy {np.__version__}; load average {os.getloadavg()[0]:.2f} (other "
          f"processes on the cores disturb every timing)")
    peak_flops = dgemm_rate(dgemm_size)
    dram = copy_bandwidth(dram_doubles), 8 * dram_doubles  # 2**26: two 512 MB arrays, beyond the 300 MB L3
    rows = [measure_size(n, steps if n < sizes[-1] else steps_largest, repeats, two_threads) for n in sizes]
    report(rows, peak_flops, dram, two_threads, large)
    print(f"load average at the end: {os.getloadavg()[0]:.2f}")
    figure(rows, two_threads, args.figure)


if __name__ == "__main__":
    sys.exit(main())
