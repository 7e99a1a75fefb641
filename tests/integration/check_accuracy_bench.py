#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""`kiln bench accuracy` on a tiny grid: its table is whole and its numbers sane.

Usage: check_accuracy_bench.py KILN

Runs the bench into a temporary folder and checks accuracy.csv: the columns
in order, every row complete, every number finite and in its range, the PSNR
the RMSE's, an RMSE never above its max abs, the step in a setting the
step_cells column's, every RMSE within max abs / sqrt(channels) .. max abs, errors that fall as the step shrinks, and accuracy.md's
first table one row per CSV row. Exits 1 naming every problem.
"""
import csv
import math
import re
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

COLUMNS = ["volume", "knob", "setting", "reconstruction", "integration", "max_error", "step_cells",
           "opacity_correction", "early_termination", "precision", "compression", "seconds", "rmse_cells",
           "max_abs_cells", "rmse", "psnr_db", "max_abs", "partial_bytes", "blocks_over_budget"]
POINTS = 134  # the grid of knobs the bench sweeps
SIZE = 12  # --size: the images are SIZE x SIZE
CHANNELS = 4 * SIZE * SIZE
VOLUMES = {"ml", "ml sharp", "star", "star sharp"}
KNOBS = {"step x filter", "opacity correction off", "early termination (opaque variant)", "partial precision",
         "dump compression", "integration x step", "error budget"}

problems = []


def check(ok, what):
    if not ok:
        problems.append(what)
    return ok


def number(row, column, line):
    try:
        x = float(row[column])
    except (TypeError, ValueError):
        check(False, f"line {line}: {column} '{row[column]}' is not a number")
        return None
    return x if check(math.isfinite(x), f"line {line}: {column} {x} is not finite") else None


def main():
    kiln = sys.argv[1]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        run = subprocess.run([kiln, "bench", "accuracy", "--cells", "8", "--size", str(SIZE), "--repeats", "1",
                              "--out", str(out)], capture_output=True, text=True, timeout=120)
        if run.returncode != 0:
            print(f"kiln bench accuracy exited {run.returncode}:\n{run.stderr}")
            return 1
        check(f"{POINTS} points; " in run.stdout, f"stdout does not say '{POINTS} points': {run.stdout!r}")
        with open(out / "accuracy.csv", newline="") as f:
            table = list(csv.reader(f))
        md = (out / "accuracy.md").read_text()

    if not check(table and table[0] == COLUMNS, f"header {table[0] if table else None}; expected {COLUMNS}"):
        return report()
    rows = []
    for line, cells in enumerate(table[1:], start=2):
        if check(len(cells) == len(COLUMNS), f"line {line}: {len(cells)} fields; expected {len(COLUMNS)}"):
            rows.append((line, dict(zip(COLUMNS, cells))))
    check(len(table) - 1 == POINTS, f"{len(table) - 1} rows; expected {POINTS}")

    # (volume, knob, reconstruction, integration) -> [(step, rmse_cells)] of the step sweeps
    sweeps = defaultdict(list)
    for line, r in rows:
        check(r["volume"] in VOLUMES, f"line {line}: volume '{r['volume']}'")
        check(r["knob"] in KNOBS, f"line {line}: knob '{r['knob']}'")
        check(r["reconstruction"] in {"nearest", "trilinear", "cubic-bspline"}, f"line {line}: reconstruction")
        check(r["integration"] in {"point-sampled", "pre-integrated"}, f"line {line}: integration")
        check(r["precision"] in {"f32", "f16", "u16", "u8"}, f"line {line}: precision '{r['precision']}'")
        check(re.fullmatch(r"none|lz4|zstd:\d+", r["compression"]) is not None, f"line {line}: compression")
        v = {c: number(r, c, line) for c in COLUMNS[5:9] + COLUMNS[11:]}
        if None in v.values():
            continue
        check(v["max_error"] >= 0, f"line {line}: max_error {v['max_error']} < 0")
        check(0 < v["step_cells"] <= 8, f"line {line}: step_cells {v['step_cells']}")
        check(v["opacity_correction"] in (0, 1), f"line {line}: opacity_correction {v['opacity_correction']}")
        check(0.5 < v["early_termination"] <= 1, f"line {line}: early_termination {v['early_termination']}")
        check(0 < v["seconds"] < 10, f"line {line}: seconds {v['seconds']}")
        # Errors of premultiplied channels in [0, 1]. Over the n channels of
        # the image, max abs / sqrt(n) <= RMSE <= max abs (the worst channel
        # alone gives sum d^2 >= max^2): an RMSE off by a square root (a mean
        # square, a mean abs) leaves that band.
        for rmse, worst in (("rmse_cells", "max_abs_cells"), ("rmse", "max_abs")):
            check(0 < v[rmse] <= 1, f"line {line}: {rmse} {v[rmse]}")
            check(0 < v[worst] <= 1, f"line {line}: {worst} {v[worst]}")
            check(v[rmse] <= v[worst] * (1 + 1e-5), f"line {line}: {rmse} {v[rmse]} > {worst} {v[worst]}")
            check(v[rmse] * (1 + 1e-5) >= v[worst] / math.sqrt(CHANNELS),
                  f"line {line}: {rmse} {v[rmse]} < {worst} {v[worst]} / sqrt({CHANNELS})")
        # PSNR of a [0, 1] signal: -20 log10(RMSE), printed to 0.01 dB.
        check(abs(v["psnr_db"] + 20 * math.log10(v["rmse"])) <= 0.006,
              f"line {line}: psnr_db {v['psnr_db']} is not -20 log10(rmse {v['rmse']})")
        for c in ("partial_bytes", "blocks_over_budget"):
            check(v[c] == int(v[c]) and v[c] >= 0, f"line {line}: {c} {r[c]} is not a count")
        check(v["partial_bytes"] > 0, f"line {line}: partial_bytes 0")
        if r["knob"] in ("step x filter", "integration x step"):
            m = re.fullmatch(r".* ([0-9.]+) cell", r["setting"])
            if check(m is not None, f"line {line}: setting '{r['setting']}' names no step"):
                check(float(m.group(1)) == v["step_cells"],
                      f"line {line}: setting '{r['setting']}' but step_cells {v['step_cells']}")
            sweeps[(r["volume"], r["knob"], r["reconstruction"], r["integration"])].append(
                (v["step_cells"], v["rmse_cells"]))

    # Against the same cells converged, a finer step is always closer.
    check(len(sweeps) >= 8, f"{len(sweeps)} step sweeps")
    for key, points in sweeps.items():
        points.sort(reverse=True)
        check(len(points) >= 4, f"{key}: {len(points)} steps")
        for (s0, e0), (s1, e1) in zip(points, points[1:]):
            check(e1 < e0, f"{key}: rmse_cells {e1} at step {s1} is not below {e0} at step {s0}")

    # accuracy.md's first table: a header, a rule, then one row per point, in order.
    first = md.split("\n\n")[0].strip().splitlines()
    body = [l for l in first[2:] if l.startswith("|")]
    if check(len(body) == len(rows), f"accuracy.md's table has {len(body)} rows; the CSV {len(rows)}"):
        for (line, r), l in zip(rows, body):
            cells = [c.strip() for c in l.strip("|").split("|")]
            check(cells[:3] == [r["volume"], r["knob"], r["setting"]], f"accuracy.md row {cells[:3]} vs CSV line {line}")
    return report()


def report():
    for p in problems[:40]:
        print(p)
    if problems:
        print(f"{len(problems)} problems")
        return 1
    print("accuracy table ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
