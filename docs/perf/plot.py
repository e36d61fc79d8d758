#!/usr/bin/env python3
"""Plots the CSVs written by `examples/error_vs_time.rs` (docs/PERFORMANCE.md §3).

    python3 docs/perf/plot.py docs/perf

Writes stat_sem_vs_time.png, stat_blocking.png, disc.png, drift.png into the
same folder (only for the CSVs that exist).
"""
import csv
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

d = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))


def rows(name):
    p = os.path.join(d, name)
    if not os.path.exists(p):
        return None
    with open(p) as f:
        return list(csv.DictReader(f))


OBS = ["W_b", "W_ad", "A_ad", "v_cm"]
SCENES = [
    s
    for s in ["adhered_from0.5", "polar_from0.5", "adhered_n6", "campaign_polar_none", "campaign_polar_perp"]
    if rows(f"stat_{s}_sem_vs_time.csv")
]
MARKERS = ["o", "s", "^", "D", "v"]

# 1. Statistical error against wall-clock time.
if SCENES:
    fig, axes = plt.subplots(1, len(OBS), figsize=(4.2 * len(OBS), 3.8))
    for ax, ob in zip(axes, OBS):
        for sc, mk in zip(SCENES, MARKERS):
            r = [x for x in rows(f"stat_{sc}_sem_vs_time.csv") if x["observable"] == ob]
            if not r:
                continue
            t = [float(x["wall_s"]) for x in r]
            e = [float(x["sem"]) for x in r]
            conv = [x["converged"] == "true" for x in r]
            (line,) = ax.loglog(t, e, mk + "-", ms=4, label=f"{sc}")
            # open markers: blocking plateau not reached (error underestimated)
            ax.loglog([a for a, c in zip(t, conv) if not c], [b for b, c in zip(e, conv) if not c],
                      mk, ms=7, mfc="white", color=line.get_color())
            # t^-1/2 reference through the last point
            t1, e1 = t[-1], e[-1]
            ax.loglog([t[0], t1], [e1 * (t[0] / t1) ** -0.5, e1], ":", color=line.get_color(), lw=1)
        ax.set_title(f"SEM of ⟨{ob}⟩")
        ax.set_xlabel("wall-clock time of the run (s)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("standard error (blocking)")
    axes[0].legend(title="dotted: ∝ t^(-1/2); open: no plateau", fontsize=8, title_fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "stat_sem_vs_time.png"), dpi=90)

    fig, axes = plt.subplots(1, len(OBS), figsize=(4.2 * len(OBS), 3.6))
    for ax, ob in zip(axes, OBS):
        for sc, mk in zip(SCENES, MARKERS):
            r = [x for x in rows(f"stat_{sc}_blocking.csv") if x["observable"] == ob and int(x["n_blocks"]) >= 8]
            b = [int(x["block_sweeps"]) for x in r]
            e = [float(x["sem"]) for x in r]
            err = [float(x["sem_err"]) for x in r]
            # τ_int estimate at this block length: (SEM_k / SEM_0)² / 2 samples
            every = b[0]
            tau = [(v / e[0]) ** 2 / 2 * every for v in e]
            terr = [2 * t * de / v for t, v, de in zip(tau, e, err)]
            ax.errorbar(b, tau, yerr=terr, fmt=mk + "-", ms=4, capsize=2, label=sc)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"blocking: {ob}")
        ax.set_xlabel("block length (sweeps)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("τ_int estimate (sweeps) = (SEM_k/SEM_0)²/2")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "stat_blocking.png"), dpi=90)

# 2. Discretisation error against cost per sweep.
r = rows("disc.csv")
if r:
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ms = [float(x["ms_per_sweep"]) for x in r]
    ax.loglog(ms, [abs(float(x["rel_err_sphere"])) for x in r], "o-", label="|W_b/8πκ − 1| (c0 = 0)")
    ax.loglog(ms, [abs(float(x["rel_err_c0"])) for x in r], "s-", label="|W_b/W_cont − 1| (c0 = 1)")
    for x, m in zip(r, ms):
        ax.annotate(x["N"], (m, abs(float(x["rel_err_sphere"]))), fontsize=6, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("cost of one sweep (ms), bending-only engine")
    ax.set_ylabel("relative discretisation error")
    ax.set_title("icospheres, bonds in [1.02, 1.50] (labels: N)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "disc.png"), dpi=90)

# 3. Numerical drift against run time.
files = sorted(f for f in os.listdir(d) if f.startswith("drift_") and f.endswith(".csv"))
if files:
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for f in files:
        r = rows(f)
        lab = f[len("drift_"):-4] + f" (N = {r[0]['N']})"
        s = [int(x["sweeps"]) for x in r]
        w = [float(x["wall_s"]) for x in r]
        a = [max(float(x["abs_drift"]), 1e-16) for x in r]
        axes[0].loglog(s, a, "o-", label=lab)
        # E(now) = abs / rel (the CSV's rel_drift is ÷ |E(now)|); E(0) = E(now) − change
        e0 = [float(x["abs_drift"]) / float(x["rel_drift"]) - float(x["total_change"]) for x in r]
        axes[1].loglog(w, [max(ai / abs(e), 1e-19) for ai, e in zip(a, e0)], "o-", label=lab)
    axes[0].set_xlabel("sweeps")
    axes[0].set_ylabel("|Σ accepted ΔE − (E(now) − E(0))|  (k_BT)")
    axes[1].set_xlabel("wall-clock time (s)")
    axes[1].set_ylabel("relative drift (÷ |E(0)|)")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "drift.png"), dpi=90)
print("plots written to", d)
