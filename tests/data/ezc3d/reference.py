"""What ezc3d (pip install ezc3d==1.7.2) reads from the C3D files of its test
suite (github.com/pyomeca/ezc3d-testFiles, GPL-3.0, see LICENSE), written to
expected.json for tests/it/ezc3d_files.rs: per file, the labels, the frame
count, the rate and the units; for three markers (the first, the middle and
the last), the frames missing (runs of [first, last]) and positions (mm,
ezc3d's numbers times the unit's scale) at up to three frames."""
import glob, json
import ezc3d
import numpy as np

SCALE = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "": 1.0}
out = {}
for f in sorted(glob.glob("*.c3d")):
    c = ezc3d.c3d(f, extract_forceplat_data=False)
    p = c["data"]["points"]
    point = c["parameters"]["POINT"]
    labels = [l.strip() for l in point["LABELS"]["value"]]
    units = point.get("UNITS", {}).get("value", [""])
    units = units[0].strip() if units else ""
    entry = {"labels": labels, "frames": int(p.shape[2]), "rate_hz": float(point["RATE"]["value"][0]), "units": units, "markers": {}}
    if labels:
        for m in sorted({0, len(labels) // 2, len(labels) - 1}):
            valid = ~np.isnan(p[0, m, :]) & ~(np.all(p[:3, m, :] == 0, axis=0))
            missing, runs = np.flatnonzero(~valid), []
            for k in missing:
                if runs and runs[-1][1] == k - 1:
                    runs[-1][1] = int(k)
                else:
                    runs.append([int(k), int(k)])
            seen = np.flatnonzero(valid)
            at = sorted({int(seen[0]), int(seen[len(seen) // 2]), int(seen[-1])}) if len(seen) else []
            entry["markers"][labels[m]] = {
                "missing": runs,
                "positions": {str(k): [float(v) * SCALE[units] for v in p[:3, m, k]] for k in at},
            }
    out[f] = entry
with open("expected.json", "w") as fh:
    json.dump(out, fh, indent=1)
