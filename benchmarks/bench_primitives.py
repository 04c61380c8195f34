"""Batch and scalar two-point BVP solves against scipy.integrate.solve_bvp, in one run.

The energy-optimal cubic from (p0, v0) to (p1, v1) in time T, per boid in 2-D:

* batch  -- ``primitives.cubic_coefficients`` over N boids (NumPy, validated and not): the
  weights of ``symbolic.cubic_bvp_weights`` once per boid, then a few fused array operations
  and three axis dot products per block of boids;
* scalar -- one boid on plain floats, ``kernels.cubic_bvp_scalar`` per axis (``math`` back end);
* scipy  -- ``scipy.integrate.solve_bvp`` on the same BVP written as the 4th-order ODE
  ``p'''' = 0`` (state p, p', p'', p''' per axis: the 4-state costate system), one boid per
  call, on a sample of boids (it is far slower), checked against the closed form.

Run: ``python -m benchmarks.bench_primitives [--quick]``. Prints ns per boid and the ratio of
scipy's time to ours, and whether the batch target (at most 100 ns per boid at N = 1e5, both
validated and not) holds. Times are the best of several repeats; the load average is printed
before and after, since other jobs on the machine inflate them.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_bvp

from benchmarks._common import best_time, load_average, machine_line, parser
from primitives import cubic_coefficients, kernels

__all__ = ["TARGET_NS", "TARGET_N", "problems", "scalar_solve", "scipy_solve", "main"]

#: Batch target: ns per boid at N = TARGET_N (validated and not).
TARGET_NS, TARGET_N = 100.0, 10**5


def problems(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    T = rng.uniform(0.5, 3.0, n)
    p0, v0, p1, v1 = (rng.normal(size=(n, 2)) for _ in range(4))
    return T, p0, v0, p1, v1


def scalar_solve(T, p0x, p0y, v0x, v0y, p1x, p1y, v1x, v1y, f):
    ax, bx = f(T, p1x - p0x - v0x * T, v1x - v0x)
    ay, by = f(T, p1y - p0y - v0y * T, v1y - v0y)
    return bx, by, ax, ay


def scipy_solve(T, p0, v0, p1, v1):
    d = p0.shape[0]

    def rhs(t, y):
        return np.vstack([y[d:], np.zeros((d, y.shape[1]))])

    def bc(ya, yb):
        return np.concatenate([ya[:d] - p0, ya[d:2 * d] - v0, yb[:d] - p1, yb[d:2 * d] - v1])

    x = np.linspace(0.0, T, 5)
    y0 = np.zeros((4 * d, x.size))
    y0[:d] = p0[:, None] + (p1 - p0)[:, None] * x / T
    sol = solve_bvp(rhs, bc, x, y0, tol=1e-8)
    return sol.sol(0.0)[2 * d:3 * d], sol.sol(0.0)[3 * d:]


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--quick", action="store_true", help="smaller sizes and repeats")
    args = ap.parse_args(argv)
    sizes = [10**3, 10**4, 10**5] if args.quick else [10**3, 10**4, 10**5, 10**6]
    n_scipy = 50 if args.quick else 200
    n_scalar = 2000 if args.quick else 20000

    # scipy reference, per boid, on a sample
    T, p0, v0, p1, v1 = problems(n_scipy, seed=1)
    u0_ref, jerk_ref, _ = cubic_coefficients(T, p0, v0, p1, v1)
    t = time.perf_counter()
    worst = 0.0
    for i in range(n_scipy):
        u0, jerk = scipy_solve(T[i], p0[i], v0[i], p1[i], v1[i])
        worst = max(worst, float(np.max(np.abs(u0 - u0_ref[i]))),
                    float(np.max(np.abs(jerk - jerk_ref[i]))))
    scipy_ns = (time.perf_counter() - t) / n_scipy * 1e9

    # scalar path
    f = kernels.cubic_bvp_scalar()
    T, p0, v0, p1, v1 = problems(n_scalar, seed=2)
    rows = [tuple(float(x) for x in (T[i], *p0[i], *v0[i], *p1[i], *v1[i]))
            for i in range(n_scalar)]

    def run_scalar():
        for r in rows:
            scalar_solve(*r, f)

    scalar_ns = best_time(run_scalar, 3)[0] / n_scalar * 1e9

    lines = [f"{machine_line()} (times are best of repeats; "
             "'cpu' is this process's CPU time)",
             f"solve_bvp (per boid, {n_scipy} boids, max |diff| vs closed form "
             f"{worst:.1e}): {scipy_ns:,.0f} ns/boid", "",
             f"{'path':<24}{'N':>9}{'ns/boid':>10}{'cpu ns':>9}{'scipy/ours':>12}",
             f"{'scalar (math, 1 boid)':<24}{1:>9}{scalar_ns:>10.1f}{'':>9}"
             f"{scipy_ns / scalar_ns:>12.0f}"]
    at_target = {}
    for n in sizes:
        data = problems(n)
        repeat = 30 if n <= 10**4 else (20 if n <= 10**5 else 5)
        for label, validate in (("batch (validated)", True), ("batch (validate=False)", False)):
            def run(v=validate, x=data):
                cubic_coefficients(*x, validate=v)

            ns = best_time(run, repeat)[0] / n * 1e9
            cpu = best_time(run, repeat, time.process_time)[0] / n * 1e9
            lines.append(f"{label:<24}{n:>9}{ns:>10.1f}{cpu:>9.1f}{scipy_ns / ns:>12.0f}")
            if n == TARGET_N:
                at_target[validate] = ns
    if at_target:
        ok = max(at_target.values()) <= TARGET_NS
        lines += ["", f"target <= {TARGET_NS:.0f} ns/boid at N = {TARGET_N:.0e}: "
                  f"{'met' if ok else 'NOT met'} (validated {at_target[True]:.1f}, "
                  f"validate=False {at_target[False]:.1f}); load average now "
                  f"{load_average()[0]:.2f}"]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
