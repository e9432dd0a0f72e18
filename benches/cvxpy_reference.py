#!/usr/bin/env python3
"""The issue's reference point, measured on the same machine: the H∞ LMIs of the 8-DOF car
written the usual way in CVXPY and solved by Clarabel from Python.

Reads the generalized plant that `ridegen synth SPEC --json OUT` exports (unscaled A, B1, B2,
C1, D11, D12, C2, D21) and the gain bound and decay rate of its realizable design, states the
textbook LMIs in CVXPY (no prescaling, γ as the objective, as a CVXPY user would write them)
and reports, per design, the median over several runs of the whole CVXPY call (problem
construction, canonicalization and Clarabel) and of Clarabel's own solve time.

    cargo run --release -- synth specs/full_car_8dof_seat.toml --json /tmp/synth.json
    python3 -m venv /tmp/cvx && /tmp/cvx/bin/pip install cvxpy clarabel numpy
    /tmp/cvx/bin/python benches/cvxpy_reference.py /tmp/synth.json

Designs (the same problems as `cargo bench --bench synth`, in their usual LMI form):
  * state feedback, bounded-real LMI (three blocks, in Q, Y = KQ, γ), Q ≻ 0;
  * the same with the decay rate (A → A + αI) and the gain bound ‖K‖₂ ≤ κ by the two LMIs
    Q ⪰ qI, [κ²qI Y; Yᵀ Q] ⪰ 0 (ridegen's realizable design);
  * full-order output feedback, the Scherer–Gahinet–Chilali LMI in X, Y, K̂, L̂, M̂, N̂, γ with
    the coupling [Y I; I X] ≻ 0, with the decay rate (ridegen's realizable design).
Not part of `cargo test` (CI has no CVXPY); the figures go into the README.
"""

import json
import statistics
import sys
import time

import cvxpy as cp
import numpy as np

EPS = 1e-6


def he(m):
    return m + m.T


def state_feedback(p, decay_rate=0.0, gain_bound=None):
    a, b1, b2, c1, d11, d12 = (p[k] for k in ("A", "B1", "B2", "C1", "D11", "D12"))
    n, nw, nu, nz = a.shape[0], b1.shape[1], b2.shape[1], c1.shape[0]
    q = cp.Variable((n, n), symmetric=True)
    y = cp.Variable((nu, n))
    g = cp.Variable()
    a_alpha = a + decay_rate * np.eye(n)
    m = cp.bmat(
        [
            [he(a_alpha @ q + b2 @ y), b1, (c1 @ q + d12 @ y).T],
            [b1.T, -g * np.eye(nw), d11.T],
            [c1 @ q + d12 @ y, d11, -g * np.eye(nz)],
        ]
    )
    cons = [(m + m.T) / 2 << -EPS * np.eye(n + nw + nz)]
    if gain_bound is None:
        cons.append(q >> EPS * np.eye(n))
    else:
        # s = κ²q: with q itself the coefficient κ² (10¹⁰ on the car) makes Clarabel fail.
        s = cp.Variable()
        cons.append(q - (s / gain_bound**2) * np.eye(n) >> EPS * np.eye(n))
        bound = cp.bmat([[s * np.eye(nu), y], [y.T, q]])
        cons.append((bound + bound.T) / 2 >> 0)
    return cp.Problem(cp.Minimize(g), cons), g


def output_feedback(p, decay_rate=0.0):
    a, b1, b2, c1, d11, d12, c2, d21 = (
        p[k] for k in ("A", "B1", "B2", "C1", "D11", "D12", "C2", "D21")
    )
    n, nw, nu, nz, ny = a.shape[0], b1.shape[1], b2.shape[1], c1.shape[0], c2.shape[0]
    x = cp.Variable((n, n), symmetric=True)
    y = cp.Variable((n, n), symmetric=True)
    k = cp.Variable((n, n))
    l = cp.Variable((n, ny))
    m = cp.Variable((nu, n))
    nn = cp.Variable((nu, ny))
    g = cp.Variable()
    # The decay rate as the bounded-real LMI of the shifted loop A_cl + αI: A → A + αI.
    a_alpha = a + decay_rate * np.eye(n)
    lmi = cp.bmat(
        [
            [he(a_alpha @ y + b2 @ m), (k + (a_alpha + b2 @ nn @ c2)).T, b1 + b2 @ nn @ d21, (c1 @ y + d12 @ m).T],
            [k + (a_alpha + b2 @ nn @ c2), he(x @ a_alpha + l @ c2), x @ b1 + l @ d21, (c1 + d12 @ nn @ c2).T],
            [(b1 + b2 @ nn @ d21).T, (x @ b1 + l @ d21).T, -g * np.eye(nw), (d11 + d12 @ nn @ d21).T],
            [c1 @ y + d12 @ m, c1 + d12 @ nn @ c2, d11 + d12 @ nn @ d21, -g * np.eye(nz)],
        ]
    )
    coupling = cp.bmat([[y, np.eye(n)], [np.eye(n), x]])
    cons = [
        (lmi + lmi.T) / 2 << -EPS * np.eye(2 * n + nw + nz),
        (coupling + coupling.T) / 2 >> EPS * np.eye(2 * n),
    ]
    return cp.Problem(cp.Minimize(g), cons), g


def paper_theorem1(p):
    """Eq. 37: [AQ + QAᵀ + BΦ + ΦᵀBᵀ, E_d, QC_zᵀ; ∗, −γ²I, 0; ∗, ∗, −I] ≺ 0, Q ≻ 0, in γ²."""
    a, e_d, b, c_z = (p[k] for k in ("A", "B1", "B2", "C1"))
    n, nw, nz = a.shape[0], e_d.shape[1], c_z.shape[0]
    q = cp.Variable((n, n), symmetric=True)
    phi = cp.Variable((b.shape[1], n))
    mu = cp.Variable()
    m = cp.bmat(
        [
            [he(a @ q + b @ phi), e_d, q @ c_z.T],
            [e_d.T, -mu * np.eye(nw), np.zeros((nw, nz))],
            [c_z @ q, np.zeros((nz, nw)), -np.eye(nz)],
        ]
    )
    cons = [(m + m.T) / 2 << -EPS * np.eye(n + nw + nz), q >> EPS * np.eye(n)]
    return cp.Problem(cp.Minimize(mu), cons), mu


def paper_theorem2(p):
    """Eq. 53–54 (with the corrected φ₂₂ = P₁A + AᵀP₁ + λC + Cᵀλᵀ), in γ²."""
    a, e_d, b, c_z, c = (p[k] for k in ("A", "B1", "B2", "C1", "C2"))
    n, nw, nz, ny, nu = a.shape[0], e_d.shape[1], c_z.shape[0], c.shape[0], b.shape[1]
    p1 = cp.Variable((n, n), symmetric=True)
    pm1 = cp.Variable((n, n), symmetric=True)
    x = cp.Variable((n, n))
    lam = cp.Variable((n, ny))
    phi = cp.Variable((nu, n))
    mu = cp.Variable()
    m = cp.bmat(
        [
            [he(a @ pm1 + b @ phi), (x + a).T, e_d, (c_z @ pm1).T],
            [x + a, he(p1 @ a + lam @ c), p1 @ e_d, c_z.T],
            [e_d.T, (p1 @ e_d).T, -mu * np.eye(nw), np.zeros((nw, nz))],
            [c_z @ pm1, c_z, np.zeros((nz, nw)), -np.eye(nz)],
        ]
    )
    coupling = cp.bmat([[pm1, np.eye(n)], [np.eye(n), p1]])
    cons = [
        (m + m.T) / 2 << -EPS * np.eye(2 * n + nw + nz),
        (coupling + coupling.T) / 2 >> EPS * np.eye(2 * n),
    ]
    return cp.Problem(cp.Minimize(mu), cons), mu


def measure(name, build, runs, squared=False):
    """Median times of `runs` builds and solves; γ is the objective (its root if `squared`)."""
    totals, solves, gammas = [], [], []
    for _ in range(runs):
        start = time.perf_counter()
        problem, g = build()
        try:
            problem.solve(solver=cp.CLARABEL)
        except cp.error.SolverError as e:
            print(f"{name:<58} failed: {e}")
            return
        totals.append(time.perf_counter() - start)
        solves.append(problem.solver_stats.solve_time)
        gammas.append(np.sqrt(g.value) if squared else g.value)
        iterations = problem.solver_stats.num_iters
        status = problem.status
    print(
        f"{name:<58} {status}, γ {statistics.median(gammas):.6g}, {iterations} iterations: "
        f"CVXPY {statistics.median(totals):.3f} s  (Clarabel {statistics.median(solves):.3f} s)"
    )


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    data = json.load(open(sys.argv[1]))
    plant = {k: np.array(v, dtype=float) for k, v in data["plant"].items()}
    runs = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    print(f"CVXPY {cp.__version__}, {runs} runs each (medians)")
    if data["formulation"] == "paper":
        measure("paper Theorem 1", lambda: paper_theorem1(plant), runs, squared=True)
        measure(
            "paper Theorem 2", lambda: paper_theorem2(plant), max(1, runs // 2), squared=True
        )
        return
    sf = data["state_feedback"]
    decay_rate = sf.get("decay_rate") or 0.0
    gain_bound = sf.get("gain_bound")
    of_decay = (data.get("output_feedback") or {}).get("decay_rate") or 0.0
    measure("state feedback, no bound, no decay", lambda: state_feedback(plant), runs)
    measure(
        f"state feedback, ‖K‖₂ ≤ {gain_bound:g}, Re λ ≤ −{decay_rate:g}",
        lambda: state_feedback(plant, decay_rate, gain_bound),
        runs,
    )
    measure(
        f"output feedback, Re λ ≤ −{of_decay:g}",
        lambda: output_feedback(plant, of_decay),
        max(1, runs // 2),
    )


if __name__ == "__main__":
    main()
