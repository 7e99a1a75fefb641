#!/usr/bin/env python3
"""Error against time per scene for bench/sweep_peers.py: kiln's fixed steps, pre-integration and
error budget as curves, the peers as points, the Pareto front of everything dashed.

Usage: plot_sweep.py sweep.json out.png   (matplotlib: scripts/make_accuracy_figures.sh installs it)
"""
import json
import sys

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from pareto import pareto_front  # noqa: E402  (beside this script)

rows = json.load(open(sys.argv[1]))
scenes = list(dict.fromkeys(r["scene"] for r in rows))
fig, axes = plt.subplots(1, len(scenes), figsize=(6.2 * len(scenes), 4.6), squeeze=False)
for ax, scene in zip(axes[0], scenes):
    mine = [r for r in rows if r["scene"] == scene]
    curves = {"kiln fixed step": "fixed", "kiln pre-integrated": "pre-integrated", "kiln error budget": "budget"}
    for label, prefix in curves.items():
        group = sorted((r for r in mine if r["tool"] == "kiln" and r["setting"].startswith(prefix)),
                       key=lambda r: r["seconds"])
        ax.plot([r["seconds"] for r in group], [r["rmse"] for r in group], marker="o", ms=4, label=label)
        for r in group:
            ax.annotate(r["setting"].split()[1], (r["seconds"], r["rmse"]), textcoords="offset points",
                        xytext=(3, 3), fontsize=6)
    for r in (r for r in mine if r["tool"] != "kiln"):
        ax.scatter([r["seconds"]], [r["rmse"]], marker="s", s=40, label=r["tool"])
    front = pareto_front((r["seconds"], r["rmse"]) for r in mine)
    ax.plot([t for t, _ in front], [e for _, e in front], "k--", lw=0.8, label="Pareto front")
    ax.set_xscale("log")
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())  # minor labels crowd a short log axis
    ax.set_yscale("log")
    ax.set_xlabel("s per frame, 1 thread (best of runs)")
    ax.set_ylabel("RMSE vs kiln converged, RGB over black")
    ax.set_title(f"{scene} (256³, 512²; labels: step in cells or budget)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=100)
print(f"wrote {sys.argv[2]}")
