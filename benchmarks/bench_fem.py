"""Timings of the pykolm.fem continuum solvers (a script, not a test).

    python benchmarks/bench_fem.py

Measures (goals in brackets):
1. a fourth-order non-local solve on 2000 Hermite elements with the cached
   matrices K0, K1, K2 (well under 50 ms), and the one-off assembly;
2. a two-parameter (xi, zeta) fit to a synthetic 100-bin profile (< 2 s);
3. the local model with migration (Eq. 1 law with yield stress, 200 elements).
"""

import time

import numpy as np

from pykolm.fem import LocalLaw, fit_nonlocal, nonlocal_operator, solve_local_balance, solve_nonlocal


def best_of(f, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times), float(np.median(times))


def main():
    L, n = 400.0, 2000
    q = 2 * np.pi * 20 / L
    y = (np.arange(400) + 0.5) * L / 400
    source = np.cos(q * y) + 0.3 * np.cos(3 * q * y)

    t = time.perf_counter()
    nonlocal_operator(L, n)
    t_asm = time.perf_counter() - t
    rng = np.random.default_rng(0)
    params = iter(zip(rng.uniform(1.0, 3.0, 1000), rng.uniform(0.0, 0.9, 1000)))

    def solve():
        xi, t_ = next(params)
        solve_nonlocal(y, source, L, xi=xi, zeta=t_ * xi, n_elements=n)

    op = nonlocal_operator(L, n)
    load = op.load(source, y)

    def solve_only():
        xi, t_ = next(params)
        op.solve(load, xi, t_ * xi)

    print(f"assembly of K0, K1, K2 on {n} elements (once per mesh): {1e3 * t_asm:.1f} ms")
    b, m = best_of(solve, 30)
    print(f"4th-order solve_nonlocal, {n} elements, 400-bin source: best {1e3 * b:.2f} ms, median {1e3 * m:.2f} ms")
    b, m = best_of(solve_only, 30)
    print(f"  of which factorise + solve (cached load): best {1e3 * b:.2f} ms, median {1e3 * m:.2f} ms")

    Lf, qf = 20.0, 2 * np.pi / 20.0
    yf = (np.arange(100) + 0.5) * Lf / 100
    xi, zeta = 1.0, 0.8
    c = xi**4 - zeta**4
    harm = [(1, 1.0), (3, 0.5), (5, 0.3)]
    local = sum(a * np.cos(k * qf * yf) for k, a in harm)
    sigma = sum(a * np.cos(k * qf * yf) / (1 + (xi * k * qf) ** 2 + c * (k * qf) ** 4) for k, a in harm)
    noisy = sigma + 0.01 * rng.standard_normal(yf.size)
    fit = fit_nonlocal(yf, noisy, local, Lf, order=4, sigma_err=np.full(yf.size, 0.01))
    b, m = best_of(lambda: fit_nonlocal(yf, noisy, local, Lf, order=4, sigma_err=np.full(yf.size, 0.01)), 5)
    print(f"4th-order fit (xi, zeta), 100 bins, {fit.n_elements} elements: best {b:.3f} s, median {m:.3f} s "
          f"(xi = {fit.xi:.3f} +- {fit.xi_err:.3f}, zeta = {fit.zeta:.3f} +- {fit.zeta_err:.3f})")

    pj = 0.842
    eta_s = LocalLaw(1.0, 0.5, 2.0, 10.0, pj, yield_stress=lambda p: 0.5 * (p - pj))
    eta_c = LocalLaw(0.5, 0.5, 2.0, 10.0, pj, yield_stress=lambda p: 1.0 * (p - pj))
    t = time.perf_counter()
    sol = solve_local_balance(eta_s, eta_c, amplitude=1e-3, mode=1, L=20.0, phi_mean=0.83)
    print(f"local model with migration, 200 elements, {len(sol.eps_path)} eps levels, "
          f"{sol.newton_iterations} Newton steps: {time.perf_counter() - t:.2f} s")


if __name__ == "__main__":
    main()
