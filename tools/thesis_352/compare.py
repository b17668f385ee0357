#!/usr/bin/env python3
"""Thesis §3.5.2 comparison: Cases 1-3 on the realistic curved track (Figs. 3.21-3.28).

Dev tooling only (never a runtime dependency of railsim). Reads the `rail_history.csv` and
`sleeper_history.csv` that `railsim fe` (Case 1) and the co-simulation FE side (Cases 2, 3)
write at the four thesis locations, and writes:

* `fig_vertical_<loc>.png`, `fig_lateral_<loc>.png`: rail displacement vs time at each location
  for every case, both rails, plus the differences of Cases 2 and 3 against Case 1 in percent of
  the larger of the two peaks (the thesis' panels (b)), over the thesis' sampling intervals;
* `results.md` and `results.json`: peaks per case, rail and location, and the differences
  (Cases 2, 3 against Case 1, and Case 3 against Case 2: the track's feedback on the vehicle).

Time alignment: the moving loads of Case 1 run at exactly 20 m/s; the multibody vehicle of
Cases 2-3 holds its wheelsets' spin at V/r0 (mb-vehicle: the forward speed is not a prescribed
coordinate), so it drifts ahead by a few tenths of a percent in the curve (35 ms ≈ 0.7 m by
s = 580 m). The percentage panels therefore compare each case shifted in time so that its
leading-bogie passage (the time of the minimum vertical displacement of rail 0 within
±0.5 s of the nominal arrival) coincides with Case 1's; the shift is reported (`*_shift_s`).
Unshifted curves are drawn in the left panels.

Lateral displacement is the component along the rail's lateral unit vector n (pointing left,
horizontal part), from the global (ux, uy) with the design heading of the layout in
`configs/tracks/curved-thesis-approx.toml` (θ(s) = ∫κ ds, straight 130 m, clothoid 120 m to
κ = -0.0023 1/m, circle 600 m, clothoid 120 m, straight 130 m); vertical is uz (global z up,
the cant rotation of n is ignored: at 0.10 m cant over 1.7 m, cos 3.4° = 0.998).

Usage: compare.py --case1 DIR --case2 DIR --case3 DIR --out DIR
"""
import argparse
import csv
import json
import math
import os
import sys

import numpy as np

LAYOUT = [("straight", 130.0, 0.0, 0.0), ("clothoid", 120.0, 0.0, -0.0023),
          ("circular", 600.0, -0.0023, -0.0023), ("clothoid", 120.0, -0.0023, 0.0),
          ("straight", 130.0, 0.0, 0.0)]

# Thesis sampling locations (s of the output points of configs/cases/thesis-3-5-2-case*.toml),
# chosen so that the leading axle (s = 40 m at t = 0, 20 m/s) passes them at the thesis'
# sampling times t = (s - 40)/20 = 0.5, 8, 27, 45.5 s (Figs. 3.21-3.28).
START_S, SPEED = 40.0, 20.0
LOCATIONS = [("before-first-transition", 50.0), ("first-transition", 200.0),
             ("curve", 580.0), ("second-transition", 950.0)]


def heading(s):
    """Design heading θ(s) [rad] = ∫0^s κ ds for the piecewise-linear curvature of LAYOUT."""
    th, s0 = 0.0, 0.0
    for _, length, k0, k1 in LAYOUT:
        ds = min(max(s - s0, 0.0), length)
        th += k0 * ds + 0.5 * (k1 - k0) * ds * ds / length
        s0 += length
    return th


def read_csv(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        head = next(r)
        cols = {h: [] for h in head}
        for row in r:
            for h, v in zip(head, row):
                cols[h].append(float(v))
    return cols


def find(cols, rail, s, q):
    for k in cols:
        if k.startswith(f"rail{rail}_s") and k.endswith(f"_{q}"):
            mid = k[len(f"rail{rail}_s"):-len(f"_{q}")]
            if abs(float(mid) - s) < 1e-6:
                return cols[k]
    raise KeyError(f"no column rail{rail}_s{s}_{q}")


def series(cols, rail, s):
    ux, uy, uz = (find(cols, rail, s, q) for q in ("ux_m", "uy_m", "uz_m"))
    th = heading(s)
    nx, ny = -math.sin(th), math.cos(th)
    lat = [a * nx + b * ny for a, b in zip(ux, uy)]
    return cols["time_s"], uz, lat


def passage_time(cols, s):
    """Time of the minimum vertical displacement of rail 0 at s within ±0.5 s of the leading
    axle's nominal arrival (the leading bogie's passage)."""
    t, z, _ = series(cols, 0, s)
    t0 = (s - START_S) / SPEED
    best = min((zi, ti) for ti, zi in zip(t, z) if t0 - 0.5 <= ti <= t0 + 0.5)
    return best[1]


def main():
    ap = argparse.ArgumentParser()
    for c in ("case1", "case2", "case3"):
        ap.add_argument(f"--{c}")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(a.out, exist_ok=True)
    cases = {}
    for name, label in (("case1", "Case 1 moving loads"), ("case2", "Case 2 vehicle forces (rigid-track vehicle, replayed)"),
                        ("case3", "Case 3 coupled")):
        d = getattr(a, name)
        if d:
            cases[name] = (label, read_csv(os.path.join(d, "rail_history.csv")))
    if "case1" not in cases:
        sys.exit("compare.py: --case1 is required (the reference of the percentage panels)")
    results = {}
    styles = {"case1": "-", "case2": "--", "case3": ":"}
    for loc, s in LOCATIONS:
        res = results.setdefault(loc, {"s_m": s})
        for comp, idx in (("vertical", 1), ("lateral", 2)):
            fig, ax = plt.subplots(1, 2, figsize=(12, 4.2))
            ref = {}
            for rail in (0, 1):
                t1, z1, y1 = series(cases["case1"][1], rail, s)
                ref[rail] = (t1, z1 if idx == 1 else y1)
            # time window: from 1 s before the leading axle reaches the point until 1 s after
            # the trailing axle (21.56 m behind) has passed it
            tc = (s - START_S) / SPEED
            lo, hi = max(0.0, tc - 1.0), tc + 21.56 / SPEED + 1.0
            for name, (label, cols) in cases.items():
                if cols["time_s"][-1] < hi:
                    # this run stopped before the whole vehicle passed the location
                    res[f"{name}.reached"] = False
                    continue
                res[f"{name}.reached"] = True
                shift = passage_time(cols, s) - passage_time(cases["case1"][1], s)
                res[f"{name}.shift_s"] = shift
                for rail in (0, 1):
                    t, z, y = series(cols, rail, s)
                    u = z if idx == 1 else y
                    sel = [(ti, ui) for ti, ui in zip(t, u) if lo <= ti <= hi]
                    if not sel:
                        continue
                    ts, us = zip(*sel)
                    rn = "left" if rail == 0 else "right"
                    ax[0].plot(ts, [v * 1e3 for v in us], styles[name],
                               label=f"{label.split(' ')[0]} {label.split(' ')[1]} {rn}")
                    peak = max(us, key=abs)
                    res[f"{name}.{rn}.{comp}_peak_m"] = peak
                    if name != "case1":
                        tr, ur = ref[rail]
                        rpk = abs(max((ui for ti, ui in zip(tr, ur) if lo <= ti <= hi), key=abs))
                        # this case, shifted by -shift, on Case 1's time grid
                        tt = [ti for ti in tr if lo <= ti <= hi]
                        ua = np.interp(np.array(tt) + shift, np.array(t), np.array(u))
                        u1 = np.interp(np.array(tt), np.array(tr), np.array(ur))
                        # % of the larger peak of the two (Case 1 has no lateral load on the
                        # straight: its lateral peak is ~0)
                        den = max(rpk, float(np.max(np.abs(ua))))
                        diff = list(zip(tt, 100.0 * (ua - u1) / den))
                        res[f"{name}.{rn}.{comp}_max_abs_diff_m"] = float(np.max(np.abs(ua - u1)))
                        if diff:
                            td, dd = zip(*diff)
                            ax[1].plot(td, dd, styles[name], label=f"{name} − case1, {rn}")
                            res[f"{name}.{rn}.{comp}_max_diff_pct_of_larger_peak"] = float(max(dd, key=abs))
            # Case 3 against Case 2: the same vehicle, with and without the track's feedback
            # on the vehicle (two-way vs one-way coupling), aligned on their own passages.
            if res.get("case2.reached") and res.get("case3.reached"):
                c2, c3 = cases["case2"][1], cases["case3"][1]
                d23 = passage_time(c3, s) - passage_time(c2, s)
                res["case3_vs_case2.shift_s"] = d23
                for rail in (0, 1):
                    rn = "left" if rail == 0 else "right"
                    t2, z2, y2 = series(c2, rail, s)
                    t3, z3, y3 = series(c3, rail, s)
                    u2 = np.array(z2 if idx == 1 else y2)
                    u3 = np.array(z3 if idx == 1 else y3)
                    t2a = np.array(t2)
                    m = (t2a >= lo) & (t2a <= hi)
                    tt = t2a[m]
                    a3 = np.interp(tt + d23, np.array(t3), u3)
                    den = max(float(np.max(np.abs(u2[m]))), float(np.max(np.abs(a3))))
                    dd = 100.0 * (a3 - u2[m]) / den
                    res[f"case3_vs_case2.{rn}.{comp}_max_abs_diff_m"] = float(np.max(np.abs(a3 - u2[m])))
                    res[f"case3_vs_case2.{rn}.{comp}_max_diff_pct_of_larger_peak"] = float(dd[np.argmax(np.abs(dd))])
                    ax[1].plot(tt, dd, "-.", label=f"case3 − case2, {rn}")
            ax[0].set_xlabel("time [s]")
            ax[0].set_ylabel(f"{comp} rail displacement [mm]")
            ax[0].set_title(f"{loc} (s = {s:g} m)")
            ax[0].legend(fontsize=7)
            ax[0].grid(True)
            ax[1].set_xlabel("time [s]")
            ax[1].set_ylabel("difference, time-aligned [% of the larger peak]")
            ax[1].grid(True)
            if ax[1].lines:
                ax[1].legend(fontsize=7)
            fig.tight_layout()
            fig.savefig(os.path.join(a.out, f"fig_{comp}_{loc}.png"), dpi=110)
            plt.close(fig)
    with open(os.path.join(a.out, "results.json"), "w") as f:
        json.dump(results, f, indent=1, sort_keys=True)
    with open(os.path.join(a.out, "results.md"), "w") as f:
        f.write("| location | s [m] | quantity | " + " | ".join(cases) + " |\n")
        f.write("|---|---|---|" + "---|" * len(cases) + "\n")
        for loc, s in LOCATIONS:
            r = results[loc]
            for comp in ("vertical", "lateral"):
                for rn in ("left", "right"):
                    vals = [r.get(f"{c}.{rn}.{comp}_peak_m") for c in cases]
                    cells = ["—" if v is None else f"{v * 1e3:.3f} mm" for v in vals]
                    f.write(f"| {loc} | {s:g} | {rn} {comp} peak | " + " | ".join(cells) + " |\n")
        if any("case3_vs_case2.shift_s" in results[loc] for loc, _ in LOCATIONS):
            f.write("\nCase 3 − Case 2 (time-aligned on their own passages): largest difference, in mm and in %"
                    " of the larger peak of the two\n\n")
            f.write("| location | s [m] | quantity | max abs diff | % of peak | shift [s] |\n|---|---|---|---|---|---|\n")
            for loc, s in LOCATIONS:
                r = results[loc]
                if "case3_vs_case2.shift_s" not in r:
                    continue
                for comp in ("vertical", "lateral"):
                    for rn in ("left", "right"):
                        d = r[f"case3_vs_case2.{rn}.{comp}_max_abs_diff_m"]
                        pc = r[f"case3_vs_case2.{rn}.{comp}_max_diff_pct_of_larger_peak"]
                        f.write(f"| {loc} | {s:g} | {rn} {comp} | {d * 1e3:.4f} mm | {pc:.2f} % |"
                                f" {r['case3_vs_case2.shift_s']:.4f} |\n")
    print(json.dumps(results, indent=1, sort_keys=True))


if __name__ == "__main__":
    main()
