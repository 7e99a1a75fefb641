#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Start-up of the light sub-commands, as a user (or a 10,000-task Slurm
array, or a loop over a dump folder) pays it: wall time and peak resident
memory of whole `kiln` processes. The goal is <= 30 ms and <= 25 MB each.
Baselines measured in the same run: an empty process (/bin/true, what any
command costs at least) and, with --baseline PATH, another kiln build.

Run: python3 bench/bench_startup.py [--kiln build/bin/kiln] [--baseline OLD/bin/kiln] [--repeats 20]
"""
import argparse
import os
import pathlib
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import timed  # noqa: E402

GOAL_MS, GOAL_MB = 30.0, 25.0


def commands(work):
    dump = sorted((work / "dumps").rglob("*.kiln"))[0]
    images = sorted((work / "images").glob("*.png"))
    return [
        ("--help", ["--help"]),
        ("dump info", ["dump", "info", dump]),
        ("dump verify", ["dump", "verify", dump]),
        ("jobs plan", ["jobs", "plan"]),
        ("jobs plan --paper", ["jobs", "plan", "--paper"]),
        ("compare", ["compare", images[0], images[-1], "--tolerance", "1"]),
    ]


def main():
    here = pathlib.Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kiln", default=str(here / "build/bin/kiln"))
    ap.add_argument("--baseline", help="another kiln to measure in the same run")
    ap.add_argument("--repeats", type=int, default=20)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="kiln-bench-startup-") as tmp:
        work = pathlib.Path(tmp)
        timed.run_once([a.kiln, "demo", "--out", work, "--bricks", "2x2x1", "--image", "128x128", "--dumps", "2",
                        "--format", "png", "--no-movie"])
        empty = timed.run_repeated(["/bin/true"], a.repeats)
        print(f"start-up, {a.repeats} runs each, median wall time and peak RSS (goal <= {GOAL_MS:.0f} ms, "
              f"<= {GOAL_MB:.0f} MB; {timed.note()})")
        # jobs plan keeps the rates it measures: measure them once, in a cache of this run's own.
        os.environ["KILN_CACHE_DIR"] = str(work / "cache")
        for _, kiln in [("kiln", a.kiln)] + ([("baseline", a.baseline)] if a.baseline else []):
            timed.run_once([kiln, "jobs", "plan"])
        print(f"  {'/bin/true (an empty process)':34} {empty[0] * 1e3:7.1f} ms {empty[2]:6.1f} MB")
        kilns = [("kiln", a.kiln)] + ([("baseline", a.baseline)] if a.baseline else [])
        width = 34
        header = f"  {'command':{width}}" + "".join(f" {name + ' ms':>12} {name + ' MB':>12}" for name, _ in kilns)
        if a.baseline:
            header += "  time ratio  RSS ratio"
        print(header)
        worst = (0.0, 0.0)
        for label, args in commands(work):
            row, figures = f"  {label:{width}}", []
            for _, kiln in kilns:
                median, _, rss, _ = timed.run_repeated([kiln] + args, a.repeats)
                figures.append((median, rss))
                row += f" {median * 1e3:12.1f} {rss:12.1f}"
            if a.baseline:
                row += f"  {figures[0][0] / figures[1][0]:9.2f}x {figures[0][1] / figures[1][1]:9.2f}x"
            ok = figures[0][0] * 1e3 <= GOAL_MS and figures[0][1] <= GOAL_MB
            worst = (max(worst[0], figures[0][0] * 1e3), max(worst[1], figures[0][1]))
            print(row + ("" if ok else "   above the goal"))
        print(f"slowest {worst[0]:.1f} ms, largest {worst[1]:.1f} MB: "
              f"{'within' if worst[0] <= GOAL_MS and worst[1] <= GOAL_MB else 'NOT within'} the goal")


if __name__ == "__main__":
    main()
