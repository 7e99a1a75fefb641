#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Finish from files, as a user waits for it: a whole `kiln finish` process
(start-up, reading and checking the dumps, decoding, compositing, PNG at the
default settings, durable writes) on dump files written by `kiln demo`, on
one core. Reported in float partial pixels per second (16 bytes a pixel,
what is composited; the unit of the paper's finish rate) and as a fraction of
the memory bandwidth of the same core measured in the same run (STREAM's
triad, bench_triad). Goal: >= 1 GB/s per core. With --baseline PATH another
kiln build writes the same demo's dumps and finishes them in the same run,
for a before/after ratio of the whole thing (an older build may not read
newer dumps), and this kiln finishes the baseline's dumps beside its own
(what the dump format costs: bytes and finish time). With --codecs this kiln
writes the demo once per dump compression (LZ4, zstd) and finishes each: the
codec's cost alone, the rest of the code the same.

Run: python3 bench/bench_finish_files.py [--kiln build/bin/kiln] [--baseline OLD/bin/kiln] [--codecs] [--quick]
"""
import argparse
import pathlib
import re
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import timed  # noqa: E402

SUMMARY = re.compile(r"(\d+) partials, ([\d.]+) M partial pixels")


def finish(kiln, dumps, out, fmt, repeats):
    argv = timed.pinned([kiln, "finish", dumps, "--out", out, "--overwrite", "--format", fmt, "-q"])
    best, rss, text = 1e30, 0.0, ""
    for _ in range(repeats):
        s, m, text = timed.run_once(argv, timed.one_core_env())
        best, rss = min(best, s), max(rss, m)
    match = SUMMARY.search(text)
    if match:
        pixels = float(match.group(2)) * 1e6
    else:  # an older kiln's summary: MiB of f16 partial pixels
        old = re.search(r"([\d.]+) MiB of partial pixels", text)
        pixels = float(old.group(1)) * (1 << 20) / 8
    return best, rss, pixels


def main():
    here = pathlib.Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kiln", default=str(here / "build/bin/kiln"))
    ap.add_argument("--triad", default=str(here / "build/bench/bench_triad"))
    ap.add_argument("--baseline", help="another kiln to measure on the same dumps")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="64 bricks only, 2 dumps")
    ap.add_argument("--codecs", action="store_true", help="also compare the dump compressions")
    a = ap.parse_args()
    _, _, triad_text = timed.run_once(timed.pinned([a.triad, "256"]))
    triad = float(triad_text.split()[-1])
    print(f"memory bandwidth, one core (STREAM triad): {triad:.2f} GB/s")
    print("kiln finish on demo dumps (1024x1024, f16, each build's default compression), one core (taskset -c 0, OMP_NUM_THREADS=1), "
          f"best of {a.repeats}, process included:")
    kilns = [("kiln", a.kiln)] + ([("baseline", a.baseline)] if a.baseline else [])
    print(f"  {'bricks':>6} {'format':>6} {'build':>9} {'M pixels':>9} {'seconds':>8} {'GB/s':>7} {'of triad':>9} "
          f"{'RSS MB':>7}")
    cases = [("4x4x4", 64)] + ([] if a.quick else [("8x8x8", 512)])
    with tempfile.TemporaryDirectory(prefix="kiln-bench-finish-") as tmp:
        for bricks, count in cases:
            work = pathlib.Path(tmp) / bricks
            demo(a.kiln, work, bricks)
            if a.baseline:
                demo(a.baseline, work / "baseline-demo", bricks)
            own = {"kiln": work / "dumps", "baseline": work / "baseline-demo" / "dumps"}
            for fmt in ["png", "ppm"]:
                rates = []
                for name, kiln in kilns:
                    seconds, rss, pixels = finish(kiln, own[name], work / f"out-{name}", fmt, a.repeats)
                    rate = pixels * 16 / seconds / 1e9
                    rates.append(rate)
                    print(f"  {count:>6} {fmt:>6} {name:>9} {pixels / 1e6:9.2f} {seconds:8.3f} {rate:7.2f} "
                          f"{rate / triad:8.0%} {rss:7.1f}")
                if len(rates) == 2:
                    print(f"  {'':>6} {fmt:>6} {'':>9} kiln is {rates[0] / rates[1]:.2f}x the baseline")
            if a.baseline:
                dump_formats(a, work, count)
            if a.codecs:
                codecs(a, work, bricks, count)


def demo(kiln, out, bricks, *extra):
    timed.run_once([kiln, "demo", "--out", out, "--bricks", bricks, "--image", "1024x1024",
                    "--dumps", "2", "--format", "ppm", "--no-movie", *extra])


def folder_bytes(folder):
    return sum(f.stat().st_size for f in pathlib.Path(folder).rglob("*") if f.is_file())


def dump_formats(a, work, count):
    """What the dumps themselves cost: the same demo written by the baseline,
    then both sets finished by this kiln (PPM, so the encoder weighs least)."""
    old = work / "baseline-demo"
    times = []
    for name, dumps in [("kiln's", work / "dumps"), ("baseline's", old / "dumps")]:
        seconds, _, _ = finish(a.kiln, dumps, work / "out-formats", "ppm", a.repeats)
        times.append(seconds)
        print(f"  {count:>6}    ppm  kiln on {name} dumps: {folder_bytes(dumps) / 2**20:.1f} MiB, {seconds:.3f} s")
    print(f"  {'':>6}    ppm  kiln's dumps finish {times[1] / times[0]:.2f}x faster")


def codecs(a, work, bricks, count):
    """The dump compression alone: this kiln writes the demo with each and
    finishes each (PPM)."""
    results = []
    for codec in ["lz4", "zstd:1", "zstd:3"]:
        out = work / f"demo-{codec.replace(':', '')}"
        demo(a.kiln, out, bricks, "--dump-compression", codec)
        seconds, _, pixels = finish(a.kiln, out / "dumps", work / "out-codecs", "ppm", a.repeats)
        results.append((codec, folder_bytes(out / "dumps"), seconds))
        print(f"  {count:>6}    ppm  {codec:>7} dumps: {folder_bytes(out / 'dumps') / 2**20:.1f} MiB, {seconds:.3f} s, "
              f"{pixels * 16 / seconds / 1e9:.2f} GB/s")
    base = results[0]
    for codec, size, seconds in results[1:]:
        print(f"  {'':>6}    ppm  lz4 finishes {seconds / base[2]:.2f}x faster than {codec}, "
              f"dumps {base[1] / size:.2f}x the size")


if __name__ == "__main__":
    main()
