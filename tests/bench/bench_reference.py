"""Completes out/bench/laws.json: the firmware's step times (from bench_laws) beside the Python references
measured in the same run (one scipy DARE solve of the full 6x6 problem against one gain-table lookup;
one direct numpy GMR query against the firmware's GMR), and the full step's targets
(median <= 5 us, p99.9 <= 20 us). Exit 1 when a target is missed."""

import json
import sys
import time

import numpy as np
import scipy.linalg
from scipy.special import logsumexp

from varimp_tools import strict_json


def median_us(fn, n):
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e6 * float(np.median(times))


def dare_once(rng):
    V, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = V @ np.diag(rng.uniform(1e-3, 10, 3)) @ V.T
    I, Z, dt = np.eye(3), np.zeros((3, 3)), 1e-3
    A = np.block([[I, dt * I], [Z, I]])
    B = np.vstack([0.5 * dt * dt * I, dt * I])
    P = scipy.linalg.solve_discrete_are(A, B, np.block([[Q / 1e-6, Z], [Z, Z]]), np.eye(3))
    return np.linalg.solve(np.eye(3) + B.T @ P @ B, B.T @ P @ A)


def numpy_gmr_query(w, mu, S_inv_xx, logdet, A, x):
    dx = x - mu[:, :3]
    logp = np.log(w) - 0.5 * logdet - 0.5 * np.einsum("ki,kij,kj->k", dx, S_inv_xx, dx)
    h = np.exp(logp - logsumexp(logp))
    y = np.einsum("k,ki->i", h, mu[:, 3:] + np.einsum("kij,kj->ki", A, dx))
    L = np.array([[y[0], 0, 0], [y[1], y[2], 0], [y[3], y[4], y[5]]])
    return L @ L.T


def main():
    c_json, out_path = sys.argv[1], sys.argv[2]
    with open(c_json) as f:
        laws = json.load(f)
    rng = np.random.default_rng(0)
    K = 5
    mu = rng.normal(size=(K, 9))
    S = np.array([np.eye(9) * 0.01 + 0.001 for _ in range(K)])
    S_inv_xx = np.linalg.inv(S[:, :3, :3])
    A = np.einsum("kij,kjl->kil", S[:, 3:, :3], S_inv_xx)
    logdet = np.linalg.slogdet(S[:, :3, :3])[1]
    w = np.full(K, 1 / K)
    x = np.array([0.3, 0.1, 0.5])
    ref = {
        "scipy_dare_6x6_median_us": median_us(lambda: dare_once(rng), 200),
        "numpy_gmr_K5_median_us": median_us(lambda: numpy_gmr_query(w, mu, S_inv_xx, logdet, A, x), 2000),
    }
    c = laws["laws"]
    ref["lqr_table_speedup"] = ref["scipy_dare_6x6_median_us"] / c["lqr_table_gains"]["median_us"]
    ref["gmr_speedup"] = ref["numpy_gmr_K5_median_us"] / c["gmr_cds_K5"]["median_us"]
    full = c["full_door_step_case1"]
    targets = {
        "full_step_median_us_max": 5.0,
        "full_step_p999_us_max": 20.0,
        "median_met": full["median_us"] <= 5.0,
        "p999_met": full["p999_us"] <= 20.0,
    }
    laws["references"] = ref
    laws["targets"] = targets
    strict_json.write(out_path, laws)
    print(
        f"full door step: median {full['median_us']:.2f} us (<= 5), p99.9 {full['p999_us']:.2f} us (<= 20; median of "
        f"{full['rounds']} rounds: {', '.join(f'{v:.1f}' for v in full['round_p999_us'])}); "
        f"gain table {c['lqr_table_gains']['median_us']:.2f} us vs scipy DARE {ref['scipy_dare_6x6_median_us']:.0f} "
        f"us; "
        f"GMR {c['gmr_cds_K5']['median_us']:.2f} us vs numpy {ref['numpy_gmr_K5_median_us']:.1f} us"
    )
    return 0 if targets["median_met"] and targets["p999_met"] else 1


if __name__ == "__main__":
    sys.exit(main())
