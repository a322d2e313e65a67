#!/usr/bin/env bash
# The anchors of the speed figures, measured in one run on one machine:
# fingercal's criterion benches (least squares and errors in variables,
# 500 poses), the same least-squares solve by Ceres (benches/ceres) and the
# same errors-in-variables fit by ODRPACK through scipy.odr (benches/odr).
# Usage: bash benches/anchors.sh   (needs g++, apt for libceres-dev, pip for scipy)
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-target}"
bash benches/ceres/build.sh >/dev/null
python3 -c "import scipy.odr" 2>/dev/null || pip install -q scipy numpy
cargo bench --no-default-features --bench engine -- "full_solve_500|eiv_solve_500" 2>/dev/null |
  grep -E "^(full|eiv)_solve|time:" | tee /tmp/fingercal-anchors-criterion.txt
benches/ceres/finger_ceres assets/trial1.csv 1000 dense_qr autodiff | tee /tmp/fingercal-anchors-ceres.json
python3 benches/odr/odr_reference.py assets/trial1.csv --json | tee /tmp/fingercal-anchors-odr.json
python3 - <<'PY'
import json, re
text = open("/tmp/fingercal-anchors-criterion.txt").read()
# criterion's "time: [low median high]": the median, in ms.
def median_ms(name):
    block = text.split(name, 1)[1]
    value, unit = re.search(r"time:\s+\[\S+ \S+ (\S+) (\S+)", block).groups()
    return float(value) * {"ns": 1e-6, "µs": 1e-3, "us": 1e-3, "ms": 1.0, "s": 1e3}[unit]
ls, eiv = median_ms("full_solve_500"), median_ms("eiv_solve_500")
ceres = json.load(open("/tmp/fingercal-anchors-ceres.json"))["median_ms"]
odr = json.load(open("/tmp/fingercal-anchors-odr.json"))["wall_s"] * 1e3
print(f"least squares: fingercal {ls:.3f} ms, Ceres {ceres:.3f} ms: {ceres / ls:.1f}x")
print(f"errors in variables: fingercal {eiv:.3f} ms, ODRPACK {odr:.1f} ms: {odr / eiv:.1f}x")
print(f"EIV / LS in fingercal: {eiv / ls:.2f}x")
PY
