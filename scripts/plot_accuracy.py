#!/usr/bin/env python3
"""Error against time for `kiln bench accuracy`, with the Pareto front marked.

Usage: plot_accuracy.py accuracy.csv out.png
Needs matplotlib (PyPI); scripts/make_accuracy_figures.sh installs it in a venv.
"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from pareto import pareto_front  # noqa: E402  (beside this script)

rows = list(csv.DictReader(open(sys.argv[1])))
volumes = sorted({r["volume"] for r in rows})
columns = 2
rows_ = (len(volumes) + columns - 1) // columns
fig, axes = plt.subplots(rows_, columns, figsize=(6.2 * columns, 4.6 * rows_), squeeze=False)
markers = {"step x filter": "o", "opacity correction off": "x", "early termination (opaque variant)": "^",
           "partial precision": "s", "dump compression": "D", "integration x step": "P", "error budget": "*"}
for ax, volume in zip(axes.flat, volumes):
    mine = [r for r in rows if r["volume"] == volume and "opaque" not in r["knob"]]  # one reference per panel
    groups = defaultdict(list)
    for r in mine:
        key = {"step x filter": r["reconstruction"], "integration x step": r["integration"]}.get(r["knob"], r["knob"])
        groups[key].append(r)
    for key, group in groups.items():
        knob = group[0]["knob"]
        ax.scatter([1e3 * float(r["seconds"]) for r in group], [float(r["rmse_cells"]) for r in group],
                   marker=markers.get(knob, "o"), label=key, s=28)
        if knob in ("step x filter", "integration x step"):
            for r in group:
                ax.annotate(f'{float(r["step_cells"]):g}', (1e3 * float(r["seconds"]), float(r["rmse_cells"])),
                            textcoords="offset points", xytext=(3, 3), fontsize=7)
        if knob == "error budget":
            for r in group:
                ax.annotate(f'{float(r["max_error"]):g}', (1e3 * float(r["seconds"]), float(r["rmse_cells"])),
                            textcoords="offset points", xytext=(3, -9), fontsize=7)
    # Pareto front: no other point is both faster and more accurate.
    front = pareto_front((1e3 * float(r["seconds"]), float(r["rmse_cells"])) for r in mine)
    ax.plot([t for t, _ in front], [e for _, e in front], "k--", lw=1, label="Pareto front")
    ax.scatter([t for t, _ in front], [e for _, e in front], facecolors="none", edgecolors="k", s=90)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("ms per frame (best of runs)")
    ax.set_ylabel("RMSE vs the same cells converged (linear RGBA)")
    ax.set_title(f"{volume}: what accuracy costs (labels: step in cells)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
print(f"wrote {sys.argv[2]}")
