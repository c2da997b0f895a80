#!/usr/bin/env python3
"""One simulated second of the DWIG reference plant with scipy, for comparison
with `cargo bench -p selftune --bench plants` (group `dwig_one_second`).

Run by hand (not in CI): `python3 benches/python/dwig_scipy.py` (needs numpy, scipy).
It prints the wall time of (a) solve_ivp(RK45, rtol=1e-8) and (b) a fixed-step
RK4 loop in NumPy at h = 5e-5 s over one second from the nominal operating point
after a +10 % excitation step, and the final terminal voltage of each (the Rust
plant reaches 437.87 V in steady state; after 1 s it is within 0.01 V of it).
"""
import math
import time

import numpy as np
from scipy.integrate import solve_ivp

F1, P = 50.0, 2
R1, R2P, RR = 1.20, 1.20, 0.55
LL1 = LL2 = LLR = 5.0e-3
L12S, LM, N2 = 1.5e-3, 0.125, 1.065992
JM, FR = 0.25, 0.003
RC, TM, U0 = 32.0, 36.0, 462.0

W1 = 2 * math.pi * F1
R2 = N2 * N2 * R2P
L = np.array([
    [LL1 + L12S + LM, N2 * (L12S + LM), LM],
    [N2 * (L12S + LM), N2 * N2 * (LL2 + L12S + LM), N2 * LM],
    [LM, N2 * LM, LLR + LM],
])
G = np.linalg.inv(L)
R = np.array([R1 + RC, R2, RR])


def f(_t, x, u):
    pd, pq, w = x[0:6:2], x[1:6:2], x[6]
    idq, iqq = G @ pd, G @ pq
    ws = np.array([W1, W1, W1 - w])
    dpd = -R * idq + ws * pq
    dpq = -R * iqq - ws * pd
    dpd[1] += math.sqrt(2.0 / 3.0) * u
    te = 1.5 * P * (pd[2] * iqq[2] - pq[2] * idq[2])
    dx = np.empty(7)
    dx[0:6:2], dx[1:6:2] = dpd, dpq
    dx[6] = P / JM * (TM - te - FR / P * w)
    return dx


def steady(u, w):
    a = np.zeros((6, 6))
    ws = [W1, W1, W1 - w]
    for k in range(3):
        for j in range(3):
            a[2 * k, 2 * j] = -R[k] * G[k, j]
            a[2 * k + 1, 2 * j + 1] = -R[k] * G[k, j]
        a[2 * k, 2 * k + 1] = ws[k]
        a[2 * k + 1, 2 * k] = -ws[k]
    b = np.zeros(6)
    b[2] = -math.sqrt(2.0 / 3.0) * u
    return np.append(np.linalg.solve(a, b), w)


def voltage(x):
    i1d, i1q = G[0] @ x[0:6:2], G[0] @ x[1:6:2]
    return math.sqrt(1.5) * RC * math.hypot(i1d, i1q)


x0 = steady(U0, 319.905568621)
u = 1.1 * U0

t = time.perf_counter()
sol = solve_ivp(f, (0.0, 1.0), x0, args=(u,), method="RK45", rtol=1e-8, atol=1e-10)
t_ivp = time.perf_counter() - t

t = time.perf_counter()
x, h = x0.copy(), 5e-5
for _ in range(20_000):
    k1 = f(0, x, u)
    k2 = f(0, x + h / 2 * k1, u)
    k3 = f(0, x + h / 2 * k2, u)
    k4 = f(0, x + h * k3, u)
    x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
t_rk4 = time.perf_counter() - t

print(f"solve_ivp RK45 (rtol 1e-8): {t_ivp * 1e3:8.1f} ms, y(1 s) = {voltage(sol.y[:, -1]):.4f} V")
print(f"NumPy RK4, 20,000 steps:    {t_rk4 * 1e3:8.1f} ms, y(1 s) = {voltage(x):.4f} V")
