#!/usr/bin/env python3
"""Errors-in-variables reference fit of the index finger with scipy.odr (ODRPACK).

Usage: python3 odr_reference.py TRIAL.csv [--json] [--ls]

x = the glove angles theta2..theta4 (sigma 0.035 rad), y = the tracker point
(sigma 0.5 mm); the base reading is exact and enters as a constant (DESIGN §5.3).
--ls treats the angles as exact too (ordinary least squares, fit_type=2).
"""
import json
import statistics
import sys
import time
import warnings

import numpy as np

warnings.filterwarnings("ignore", category=DeprecationWarning)  # scipy.odr is deprecated from 1.17 on
from scipy import odr  # noqa: E402

SIGMA_ANGLE, SIGMA_POS = 0.035, 0.5  # paper §3.6, the defaults of `fingercal simulate`

# Table 1 order and nominal values (DESIGN §1.3, Model::index_finger).
NAMES = ["theta0", "alpha0", "alpha1", "s0", "s1", "a0", "a1", "d2", "d3", "d4",
         "alpha2", "alpha3", "alpha4", "beta2", "beta3", "beta4", "m", "b"]
NOMINAL = np.array([1.57, 1.57, -1.57, -2405, -139, 0, 0, 40, 30, 20, 0, 0, 0, 0, 0, 0, 1, 0.08])
IDENTIFIED = ["theta0", "alpha1", "s0", "s1", "a1", "d2", "d3", "d4", "b"]
IDX = [NAMES.index(n) for n in IDENTIFIED]


def endpoint(p, base, q):
    """Fingertip (3, n) for the 18 parameters p, base readings (n,) and angles q (3, n).

    Same link algebra as src/kinematics/forward.rs: each link is
    Rz(theta) Tz(s) Tx(a) Rx(alpha) Ry(beta); a DH link has beta = 0 and a
    Hayati link s = 0, a = d.
    """
    P = dict(zip(NAMES, p))
    n = q.shape[1]
    links = [  # (theta, s, a, alpha, beta)
        (np.full(n, P["theta0"]), P["s0"], P["a0"], P["alpha0"], 0.0),
        (P["m"] * base + P["b"], P["s1"], P["a1"], P["alpha1"], 0.0),
        (q[0], 0.0, P["d2"], P["alpha2"], P["beta2"]),
        (q[1], 0.0, P["d3"], P["alpha3"], P["beta3"]),
        (q[2], 0.0, P["d4"], P["alpha4"], P["beta4"]),
    ]
    x, y, z = (np.repeat(e[:, None], n, axis=1) for e in np.eye(3))  # frame -1 columns
    o = np.zeros((3, n))
    for theta, s, a, alpha, beta in links:
        ct, st = np.cos(theta), np.sin(theta)
        x1, y1 = x * ct + y * st, y * ct - x * st
        o = o + z * s + x1 * a
        ca, sa = np.cos(alpha), np.sin(alpha)
        y2, z2 = y1 * ca + z * sa, z * ca - y1 * sa
        cb, sb = np.cos(beta), np.sin(beta)
        x, y, z = x1 * cb - z2 * sb, y2, x1 * sb + z2 * cb
    return o


def full(beta):
    """The 18-vector: nominal values with the identified entries replaced (DESIGN §1.5)."""
    p = NOMINAL.astype(np.result_type(beta, float))
    p[IDX] = beta
    return p


H = 1e-30  # complex step: exact first derivatives without a step-size trade-off


def jacobian(f, v):
    """df/dv_k for every row k of v, shape (3, len(v), n), by complex step."""
    cols = []
    for k in range(len(v)):
        vc = v.astype(complex)
        vc[k] += 1j * H
        cols.append(f(vc).imag / H)
    return np.stack(cols, axis=1)


def odr_model(base):
    # The base reading is exact, so it is a constant of the model, not part of x.
    f = lambda beta, q: endpoint(full(beta), base, q)
    return odr.Model(f, fjacb=lambda beta, q: jacobian(lambda b: f(b, q), beta),
                     fjacd=lambda beta, q: jacobian(lambda x: f(beta, x), q))


def load(path):
    """(base (n,), angles (3, n), xyz (3, n), truth dict or None) of a trial CSV."""
    truth, rows, header = None, [], None
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line.startswith("# truth:"):
                truth = {k: float(v) for k, v in (kv.split("=") for kv in line[8:].split())}
            if not line or line.startswith("#"):
                continue
            if header is None:
                header = line.split(",")
            else:
                rows.append([float(v) for v in line.split(",")])
    a = np.array(rows).T
    col = {h: a[i] for i, h in enumerate(header)}
    base = col.get("base", np.zeros(a.shape[1]))  # DESIGN §1.4: no base column reads 0
    return base, np.array([col["theta2"], col["theta3"], col["theta4"]]), \
        np.array([col["x"], col["y"], col["z"]]), truth


def run(base, q, y, ls=False, repeats=3):
    """One fit from the nominal values; wall time is the median of `repeats` identical runs."""
    n = q.shape[1]
    data = odr.Data(q, y, wd=np.full((3, n), SIGMA_ANGLE ** -2), we=np.full((3, n), SIGMA_POS ** -2))
    model = odr_model(base)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        solver = odr.ODR(data, model, beta0=NOMINAL[IDX], maxit=200)
        # deriv=3: our derivatives, unchecked. ODRPACK's check (deriv=2) answers "possibly
        # not correct" here, yet the fit matches its central differences (deriv=1) to ~1e-9.
        solver.set_job(fit_type=2 if ls else 0, deriv=3)
        out = solver.run()
        times.append(time.perf_counter() - t0)
    p = len(IDX)
    # ODRPACK's iwork (scipy layout, checked against maxit): NITER follows q*p + q*m + p + 14 entries.
    niter = int(out.iwork[3 * p + 3 * 3 + p + 14])
    e = y - endpoint(full(out.beta), base, q)
    return {
        "method": "ols" if ls else "odr",
        "poses": n,
        "wall_s": statistics.median(times),
        "iterations": niter,
        "info": int(out.info),
        "stopreason": out.stopreason,
        "converged": out.info % 10 in (1, 2, 3),  # last digit 1-3: sum-of-squares or parameter convergence
        "estimates": dict(zip(IDENTIFIED, map(float, out.beta))),
        "sd_beta": dict(zip(IDENTIFIED, map(float, out.sd_beta))),
        # cov_beta is unscaled: with weights 1/sigma^2 it is the covariance for known sigmas.
        "se_known_sigma": dict(zip(IDENTIFIED, map(float, np.sqrt(np.diag(out.cov_beta))))),
        # ODRPACK divides by n - p (poses, not 3n scalars), so res_var is ~3x the reduced
        # chi-square for this 3-response model and sd_beta is ~sqrt(3) too large.
        "res_var": float(out.res_var),
        "chi2_reduced": float(out.sum_square / (3 * n - p)),
        "rms_mm": float(np.sqrt(np.mean(np.sum(e ** 2, axis=0)))),
    }


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    if len(args) != 1:
        sys.exit(__doc__)
    base, q, y, truth = load(args[0])
    r = run(base, q, y, ls="--ls" in sys.argv)
    if "--json" in sys.argv:
        print(json.dumps(r, indent=2))
        return
    print(f"{r['method']}: {r['poses']} poses, {r['iterations']} iterations, {r['wall_s'] * 1e3:.1f} ms, "
          f"info {r['info']} ({'; '.join(r['stopreason'])})")
    print(f"res_var {r['res_var']:.4g} (ODRPACK, /(n-p)), reduced chi-square {r['chi2_reduced']:.4g} (/(3n-p)), "
          f"RMS at measured inputs {r['rms_mm']:.4f} mm")
    print(f"{'param':8}{'estimate':>14}{'sd_beta':>12}{'se_known':>12}" + (f"{'truth':>14}" if truth else ""))
    for k in IDENTIFIED:
        line = f"{k:8}{r['estimates'][k]:14.6g}{r['sd_beta'][k]:12.4g}{r['se_known_sigma'][k]:12.4g}"
        print(line + (f"{truth[k]:14.6g}" if truth else ""))


if __name__ == "__main__":
    main()
