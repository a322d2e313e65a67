#!/usr/bin/env python3
"""Monte Carlo of the ODR (errors-in-variables) and OLS fits on simulated trials.

Usage: python3 montecarlo.py [--trials N] [--seed0 S] [--bin PATH] [--json]

Trial i is `fingercal simulate --seed S+i` (the paper's noise, 500 poses), fitted
from the nominal values. Per parameter: mean error vs the truth of the file's
'# truth:' line, spread (std of the estimates), mean reported standard error
and reported/spread; a ratio near 1 means the standard errors are honest.
"""
import argparse
import json
import os
import subprocess
import tempfile

import numpy as np

from odr_reference import IDENTIFIED, load, run

BIN = "/var/tmp/fingercal-target/debug/fingercal"


def summary(fits, truths):
    est = np.array([[f["estimates"][k] for k in IDENTIFIED] for f in fits])
    truth = np.array([[t[k] for k in IDENTIFIED] for t in truths])
    n = len(fits)
    spread = est.std(axis=0, ddof=1)
    rows = {}
    for j, k in enumerate(IDENTIFIED):
        sd = np.mean([f["sd_beta"][k] for f in fits])
        se = np.mean([f["se_known_sigma"][k] for f in fits])
        bias = float(np.mean(est[:, j] - truth[:, j]))
        rows[k] = {"mean_error": bias, "bias_t": bias / (spread[j] / np.sqrt(n)), "spread": float(spread[j]),
                   "sd_beta": float(sd), "sd_beta_ratio": float(sd / spread[j]),
                   "se_known_sigma": float(se), "se_known_ratio": float(se / spread[j])}
    times = [f["wall_s"] for f in fits]
    iters = [f["iterations"] for f in fits]
    return {"trials": n, "converged": sum(f["converged"] for f in fits),
            "infos": sorted({f["info"] for f in fits}), "iterations_mean": float(np.mean(iters)),
            "iterations_max": int(max(iters)), "time_per_fit_median_s": float(np.median(times)),
            "time_per_fit_mean_s": float(np.mean(times)),
            "chi2_reduced_mean": float(np.mean([f["chi2_reduced"] for f in fits])),
            "rms_mm_mean": float(np.mean([f["rms_mm"] for f in fits])), "parameters": rows}


def print_table(name, s):
    print(f"\n{name}: {s['converged']}/{s['trials']} converged (info {s['infos']}), iterations mean "
          f"{s['iterations_mean']:.1f} max {s['iterations_max']}, time per fit median "
          f"{s['time_per_fit_median_s'] * 1e3:.1f} ms (mean {s['time_per_fit_mean_s'] * 1e3:.1f}), "
          f"reduced chi2 {s['chi2_reduced_mean']:.3f}, RMS {s['rms_mm_mean']:.3f} mm")
    print(f"{'param':8}{'mean err':>12}{'t':>7}{'spread':>11}{'sd_beta':>11}{'ratio':>7}{'se_known':>11}{'ratio':>7}")
    for k, r in s["parameters"].items():
        print(f"{k:8}{r['mean_error']:12.4g}{r['bias_t']:7.1f}{r['spread']:11.4g}{r['sd_beta']:11.4g}"
              f"{r['sd_beta_ratio']:7.2f}{r['se_known_sigma']:11.4g}{r['se_known_ratio']:7.2f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--seed0", type=int, default=1)
    ap.add_argument("--bin", default=BIN)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    fits = {"odr": [], "ols": []}
    truths = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(a.trials):
            path = os.path.join(tmp, f"trial{i}.csv")
            subprocess.run([a.bin, "simulate", "--seed", str(a.seed0 + i), "-o", path],
                           check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            base, q, y, truth = load(path)
            truths.append(truth)
            fits["odr"].append(run(base, q, y, repeats=1))
            fits["ols"].append(run(base, q, y, ls=True, repeats=1))
    out = {m: summary(f, truths) for m, f in fits.items()}
    if a.json:
        print(json.dumps(out, indent=2))
        return
    print("mean err = mean(estimate - truth); t = mean err / (spread/sqrt(N)); ratio = reported / spread")
    print("sd_beta = scipy's (scaled by res_var, which divides by n-p); se_known = sqrt(diag(cov_beta)), sigmas known")
    for m in out:
        print_table(m.upper(), out[m])


if __name__ == "__main__":
    main()
