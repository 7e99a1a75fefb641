#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""What a durable file costs the solver on this machine, apart from kiln's
code: the same 2-thread render (`kiln render` of the built-in reference scene
in 4x4x4 bricks, best of its repeats) alone, and beside another process that
writes small files the way kiln's dump writer does (temporary file, fsync,
rename, fsync of the folder) at a given rate, nothing else. The hand-over
benchmark (build/bench/bench_dump) writes 64 files per frame at 32 files per
core, about 300 a second at its frame time; this shows how much of its
ratio the machine's own fsync takes. Also printed: the share of CPU time
/proc/stat counts as system and as steal (time the hypervisor took from this
machine's virtual CPUs) during each run.

Run: python3 bench/fsync_cost.py [--kiln build/bin/kiln] [--rates 300,1200] [--bytes 52000] [--rounds 3] [--dir DIR]
"""
import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent

WRITER = r"""
import os, sys, time
folder, rate, size = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
data, n, start = os.urandom(size), 0, time.perf_counter()
dfd = os.open(folder, os.O_RDONLY)
while True:
    final = os.path.join(folder, f"dump.{n % 64:03d}")
    temporary = os.path.join(folder, f".dump.{n % 64:03d}.tmp")
    fd = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.write(fd, data)
    os.fsync(fd)
    os.close(fd)
    os.rename(temporary, final)
    os.fsync(dfd)
    n += 1
    print(n, flush=True)
    wait = start + n / rate - time.perf_counter()
    if wait > 0:
        time.sleep(wait)
"""


def cpu_ticks():
    fields = open("/proc/stat").readline().split()[1:]
    return [int(v) for v in fields]


def render(kiln, repeat):
    out = subprocess.run([str(kiln), "render", "--scene", "builtin:reference", "--volume", "star", "--bricks", "4x4x4",
                          "--threads", "2", "--repeat", str(repeat)], check=True, capture_output=True, text=True).stdout
    line = [l for l in out.splitlines() if l.startswith("{")][-1]
    return json.loads(line)["best_s"]


def run(kiln, repeat, rate, size, folder):
    """(render best seconds, files written per second, system share, steal share)."""
    writer = None
    if rate > 0:
        writer = subprocess.Popen([sys.executable, "-c", WRITER, folder, str(rate), str(size)], stdout=subprocess.PIPE,
                                  text=True)
        time.sleep(0.5)  # under way before the render starts
    before, t0 = cpu_ticks(), time.perf_counter()
    seconds = render(kiln, repeat)
    after, elapsed = cpu_ticks(), time.perf_counter() - t0
    written = 0
    if writer:
        writer.terminate()
        lines = writer.communicate()[0].split()
        written = int(lines[-1]) if lines else 0
    delta = [a - b for a, b in zip(after, before)]
    total = max(1, sum(delta[:8]))
    # /proc/stat: user nice system idle iowait irq softirq steal
    return seconds, written / (elapsed + 0.5), (delta[2] + delta[5] + delta[6]) / total, delta[7] / total


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--kiln", default=str(ROOT / "build" / "bin" / "kiln"))
    ap.add_argument("--rates", default="300,1200", help="files a second beside the render (each: two fsyncs)")
    ap.add_argument("--bytes", type=int, default=52000, help="file size (the 64-brick hand-over's mean file)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=5, help="renders per kiln render process (its best is taken)")
    ap.add_argument("--dir", default=None, help="folder for the files (default: a temporary one)")
    a = ap.parse_args()
    rates = [0.0] + [float(r) for r in a.rates.split(",") if r]
    results = {r: [] for r in rates}
    with tempfile.TemporaryDirectory(prefix="kiln-fsync-", dir=a.dir) as folder:
        for round_ in range(a.rounds):
            for rate in rates:  # alternating, so the machine's drift hits each alike
                results[rate].append(run(a.kiln, a.repeat, rate, a.bytes, folder))
            print(f"fsync_cost: round {round_ + 1} of {a.rounds} done", file=sys.stderr)
    alone = statistics.median(r[0] for r in results[0.0])
    print(f"2-thread render ({a.repeat} renders a process, best), median of {a.rounds} alternating rounds; "
          f"files of {a.bytes} bytes, each written, fsync'ed, renamed, its folder fsync'ed")
    print("| files a second beside it | written a second | render s | / alone | system | steal |")
    print("|---:|---:|---:|---:|---:|---:|")
    for rate in rates:
        rs = results[rate]
        s = statistics.median(r[0] for r in rs)
        print(f"| {rate:.0f} | {statistics.median(r[1] for r in rs):.0f} | {s:.4f} | {s / alone:.3f}x | "
              f"{100 * statistics.median(r[2] for r in rs):.1f}% | {100 * statistics.median(r[3] for r in rs):.1f}% |")


if __name__ == "__main__":
    main()
