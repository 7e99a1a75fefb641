#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Rewrites the README's accuracy tables from docs/accuracy (what
`kiln bench accuracy` wrote), between the <!-- accuracy:NAME --> and
<!-- /accuracy:NAME --> markers, so the README never drifts from the run.

Run: python3 scripts/readme_accuracy.py [README.md] [docs/accuracy]
(scripts/make_accuracy_figures.sh runs it after the sweep.)
"""
import csv
import pathlib
import re
import sys


def knob_table(md_lines, volume):
    head = [l for l in md_lines[:2]]
    rows = [l for l in md_lines if l.startswith(f"| {volume} | ")]
    return head + rows


def integration_table(points):
    out = ["| volume | step (cells) | point-sampled ms | RMSE vs same cells | pre-integrated ms | RMSE vs same cells |",
           "|---|---:|---:|---:|---:|---:|"]
    for volume in ["star", "ml", "star sharp", "ml sharp"]:
        steps = {}
        for p in points:
            if p["volume"] == volume and p["knob"] == "integration x step":
                steps.setdefault(float(p["step_cells"]), {})[p["integration"]] = p
        for step in sorted(steps, reverse=True):
            pt, pre = steps[step].get("point-sampled"), steps[step].get("pre-integrated")
            if not pt or not pre:
                continue
            out.append(f"| {volume} | {step:g} | {1e3 * float(pt['seconds']):.1f} | {float(pt['rmse_cells']):.2e} | "
                       f"{1e3 * float(pre['seconds']):.1f} | {float(pre['rmse_cells']):.2e} |")
    return out


def budget_table(points):
    out = ["| volume | budget | lattice (cells) | ms | max abs error vs same cells (x budget) | RMSE vs same cells | "
           "blocks reported over budget |", "|---|---:|---:|---:|---:|---:|---:|"]
    for volume in ["ml", "star"]:
        for p in points:
            if p["volume"] != volume or p["knob"] != "error budget":
                continue
            budget, worst = float(p["max_error"]), float(p["max_abs_cells"])
            out.append(f"| {volume} | {budget:g} | {float(p['step_cells']):g} | {1e3 * float(p['seconds']):.1f} | "
                       f"{worst:.2e} ({worst / budget:.2f}) | {float(p['rmse_cells']):.2e} | {p['blocks_over_budget']} |")
    return out


def equal_error_table(md_lines):
    start = next(i for i, l in enumerate(md_lines) if l.startswith("| volume | RMSE | point-sampled ms"))
    end = start
    while end < len(md_lines) and md_lines[end].startswith("|"):
        end += 1
    return md_lines[start:end]


def main():
    readme = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "README.md")
    folder = pathlib.Path(sys.argv[2] if len(sys.argv) > 2 else "docs/accuracy")
    md_lines = (folder / "accuracy.md").read_text().splitlines()
    with open(folder / "accuracy.csv") as f:
        points = list(csv.DictReader(f))
    tables = {"ml-knobs": knob_table(md_lines, "ml"), "integration": integration_table(points),
              "budget": budget_table(points), "equal-error": equal_error_table(md_lines)}
    text = readme.read_text()
    for name, lines in tables.items():
        pattern = re.compile(rf"(<!-- accuracy:{name} -->\n).*?(\n<!-- /accuracy:{name} -->)", re.S)
        if not pattern.search(text):
            sys.exit(f"{readme}: no <!-- accuracy:{name} --> ... <!-- /accuracy:{name} --> block")
        text = pattern.sub(lambda m: m.group(1) + "\n".join(lines) + m.group(2), text)
    readme.write_text(text)
    print(f"{readme}: {len(tables)} accuracy tables rewritten from {folder}")


if __name__ == "__main__":
    main()
