#!/usr/bin/env python3
"""An independent, literal implementation of SPEC S1-S9 for the `paper` and `paper-pd`
scenarios, written from the equations (not from the Rust code): theta_a through atan2 and
wrap via atan2(sin, cos) as S6 writes them, the Hessian-vector product by a central difference
of grad V (S6 allows it), plain floats.

Usage: spec_reference.py {paper|paper-pd} TRAJECTORY_CSV [--tol 1e-6]
Compares x, y (and theta) of every row of wmr's trajectory.csv with its own run and prints the
largest difference; exits 1 if it exceeds the tolerance.
"""
import csv
import math
import sys

M, J, D, B, R = 10.0, 0.75, 0.17, 0.22, 0.05
CV, FC, CW, TC = 0.5, 0.3, 0.05, 0.03
TS, T = 0.001, 60.0
K1, K2 = math.sqrt(2) / 4, 2.0
K3, AC, DC = 5.0, 0.5, 0.05
B01, B02, AO, DO = 50.0, 135.0, 0.5, 0.01
KP, KD, TF = 6.0, 0.05, 0.01
OC, RHO, DS, DD = (3.0, 1.8), 0.2, 0.30, 0.60


def fal(e, a, d):
    if abs(e) > d:
        return math.copysign(abs(e) ** a, e)
    return e / d ** (1 - a)


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def tau_d(t):
    return (0.5 + 1.0 * math.sin(0.5 * t), 0.2 * math.sin(0.8 * t))


def deriv(s, tb, td):
    x, y, th, v, w = s
    f1 = CV * v + FC * math.tanh(v / 0.01)
    f2 = CW * w + TC * math.tanh(w / 0.01)
    vd = (M * D * w * w + tb[0] - f1 - td[0]) / M
    wd = (-M * D * v * w + tb[1] - f2 - td[1]) / J
    return (v * math.cos(th), v * math.sin(th), w, vd, wd)


def grad_v(z):
    dx, dy = z[0] - OC[0], z[1] - OC[1]
    r = math.hypot(dx, dy)
    L = r - RHO
    if L >= DD or L <= DS:
        return (0.0, 0.0)
    s = L * L
    Rr = (s - DD * DD) / (s - DS * DS)
    Rp = (DD * DD - DS * DS) / (s - DS * DS) ** 2
    k = 2 * Rr * Rp * 2 * L
    return (k * dx / r, k * dy / r)


def hess_v(z, w):
    h = 1e-6
    gp = grad_v((z[0] + h * w[0], z[1] + h * w[1]))
    gm = grad_v((z[0] - h * w[0], z[1] - h * w[1]))
    return ((gp[0] - gm[0]) / (2 * h), (gp[1] - gm[1]) / (2 * h))


def run(law):
    s = (1.0, 1.5, math.radians(60.0), 0.35, 0.2)
    x1 = [s[3], s[4]]
    x2 = [0.0, 0.0]
    u_prev = [0.0, 0.0]
    theta_a_last = s[2]
    e_prev = None
    df = [0.0, 0.0]
    n = round(T / TS)
    rows = []
    c45 = math.cos(math.radians(45.0))
    s45 = math.sin(math.radians(45.0))
    for k in range(n + 1):
        t = k * TS
        x, y, th, v, w = s
        # 2. ESO
        if law == "eso":
            for i, yi in enumerate((v, w)):
                r1 = x1[i] - yi
                x1[i] += TS * (x2[i] - B01 * r1 + u_prev[i])
                x2[i] += TS * (-B02 * fal(r1, AO, DO))
        # 3. reference
        zr = (1.2 + 0.2 * t * c45, 0.2 * t * s45)
        zrd = (0.2 * c45, 0.2 * s45)
        # 4. kinematic law
        g = grad_v((x, y))
        E = (x - zr[0] + g[0], y - zr[1] + g[1])
        ud = (-K1 * E[0], -K1 * E[1])
        zd = (v * math.cos(th), v * math.sin(th))
        hv = hess_v((x, y), zd)
        udd = (-K1 * (zd[0] - zrd[0] + hv[0]), -K1 * (zd[1] - zrd[1] + hv[1]))
        n2 = ud[0] ** 2 + ud[1] ** 2
        if n2 > 1e-12:
            theta_a = math.atan2(-ud[1], -ud[0])
            tad = (ud[0] * udd[1] - ud[1] * udd[0]) / n2
            theta_a_last = theta_a
        else:
            theta_a = theta_a_last
            tad = 0.0
        eth = wrap(th - theta_a)
        vr = ud[0] * math.cos(th) + ud[1] * math.sin(th)
        wr = -K2 * eth + tad
        # 5. dynamic law
        en = (vr - v, wr - w)
        if law == "eso":
            u = [-x2[i] + K3 * fal(en[i], AC, DC) for i in range(2)]
        else:
            prev = e_prev if e_prev is not None else en
            u = []
            for i in range(2):
                df[i] += TS / (TF + TS) * ((en[i] - prev[i]) / TS - df[i])
                u.append(KP * en[i] + KD * df[i])
            e_prev = en
        tb = (M * u[0], J * u[1])
        tr = (R / 2) * (tb[0] + tb[1] / B)
        tl = (R / 2) * (tb[0] - tb[1] / B)
        tbp = ((tr + tl) / R, B * (tr - tl) / R)
        u_prev = [tbp[0] / M, tbp[1] / J]
        rows.append((t, x, y, th))
        # 7. integrate
        if k < n:
            k1 = deriv(s, tbp, tau_d(t))
            k2 = deriv(tuple(a + TS / 2 * b for a, b in zip(s, k1)), tbp, tau_d(t + TS / 2))
            k3 = deriv(tuple(a + TS / 2 * b for a, b in zip(s, k2)), tbp, tau_d(t + TS / 2))
            k4 = deriv(tuple(a + TS * b for a, b in zip(s, k3)), tbp, tau_d(t + TS))
            s = tuple(a + TS / 6 * (p + 2 * q + 2 * r_ + w_) for a, p, q, r_, w_ in zip(s, k1, k2, k3, k4))
    return rows


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    scen, path = sys.argv[1], sys.argv[2]
    tol = float(sys.argv[sys.argv.index("--tol") + 1]) if "--tol" in sys.argv else 1e-6
    law = {"paper": "eso", "paper-pd": "pd"}[scen]
    ours = run(law)
    with open(path, newline="") as f:
        theirs = list(csv.DictReader(f))
    if len(theirs) != len(ours):
        print(f"row count differs: {len(theirs)} in {path}, {len(ours)} here")
        return 1
    worst = (0.0, 0.0)
    worst_th = 0.0
    for (t, x, y, th), row in zip(ours, theirs):
        d = math.hypot(float(row["x"]) - x, float(row["y"]) - y)
        if d > worst[0]:
            worst = (d, t)
        worst_th = max(worst_th, abs(float(row["theta"]) - th))
    print(f"{scen}: {len(ours)} rows, max position difference {worst[0]:.3e} m at t = {worst[1]:.3f} s, "
          f"max heading difference {worst_th:.3e} rad")
    return 0 if worst[0] <= tol else 1


if __name__ == "__main__":
    sys.exit(main())
