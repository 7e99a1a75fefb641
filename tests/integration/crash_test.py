#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Crash safety: `kiln finish` and the solver side's background dump writers
are killed (SIGKILL) at many points of a run. Every file published under its
own name must then be complete and valid (an image equal to the one an
uninterrupted run makes, a dump that verifies), and a rerun of the finish job
must finish the rest. Usage: crash_test.py KILN"""
import filecmp
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

KILN = sys.argv[1]
KILLS = int(os.environ.get("KILN_CRASH_KILLS", "10"))
random.seed(20261216)


def run(*args, **kwargs):
    return subprocess.run([KILN, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


def published(folder):
    """Files under their own names (not AtomicFile temporaries), relative paths."""
    out = set()
    for root, _, files in os.walk(folder):
        for f in files:
            if f.startswith(".") and ".tmp-" in f:
                continue
            out.add(os.path.relpath(os.path.join(root, f), folder))
    return out


def killed_after(seconds, *args):
    p = subprocess.Popen([KILN, *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(seconds)
    p.send_signal(signal.SIGKILL)
    p.wait()


def main():
    work = tempfile.mkdtemp(prefix="kiln-crash-")
    try:
        demo = os.path.join(work, "demo")
        r = run("demo", "--out", demo, "--gallery", "--no-movie", "--dumps", "5", "--grid", "40", "--image", "160x120",
                "--bricks", "2x2x2", "--format", "png")
        if r.returncode != 0:
            print(r.stderr)
            return 1
        dumps = os.path.join(demo, "dumps")
        ref = os.path.join(work, "ref")
        start = time.monotonic()
        r = run("finish", dumps, "--out", ref, "-q")
        duration = time.monotonic() - start
        assert r.returncode == 0, r.stderr
        expected = published(ref)
        assert len(expected) > 50, f"only {len(expected)} images: the test would prove little"

        # The finish job killed again and again into one folder, as a crashing node would.
        out = os.path.join(work, "out")
        for k in range(KILLS):
            killed_after(random.uniform(0.05, duration), "finish", dumps, "--out", out, "-q")
            for name in published(out):
                if name not in expected:
                    print(f"kill {k}: {name} is not an image of the finished run")
                    return 1
                if not filecmp.cmp(os.path.join(out, name), os.path.join(ref, name), shallow=False):
                    print(f"kill {k}: {name} is published but not complete (differs from the finished run)")
                    return 1
        partial = len(published(out))
        r = run("finish", dumps, "--out", out, "-q")
        if r.returncode != 0:
            print("the rerun failed:", r.stderr)
            return 1
        if published(out) != expected:
            print("the rerun did not finish the rest:", sorted(expected - published(out))[:5])
            return 1
        for name in expected:
            if not filecmp.cmp(os.path.join(out, name), os.path.join(ref, name), shallow=False):
                print(f"after the rerun {name} differs from the finished run")
                return 1

        # The solver side: a run's background dump writers killed mid-step.
        solver = os.path.join(work, "solver")
        start = time.monotonic()
        r = run("demo", "--out", solver, "--no-movie", "--dumps", "4", "--grid", "40", "--image", "160x120",
                "--bricks", "3x3x2", "--format", "png")
        render = time.monotonic() - start
        assert r.returncode == 0, r.stderr
        dumpfiles = 0
        for k in range(KILLS):
            shutil.rmtree(solver, ignore_errors=True)
            killed_after(random.uniform(0.05, render), "demo", "--out", solver, "--no-movie", "--dumps", "4", "--grid",
                         "40", "--image", "160x120", "--bricks", "3x3x2", "--format", "png")
            files = [os.path.join(solver, "dumps", f) for f in published(os.path.join(solver, "dumps"))
                     if f.endswith(".kiln")]
            dumpfiles += len(files)
            if files:
                v = run("dump", "verify", *files)
                if v.returncode != 0:
                    print(f"kill {k}: a published dump does not verify:\n{v.stdout}")
                    return 1
        if dumpfiles == 0:  # every kill came before the first dump: nothing above was checked
            print(f"{KILLS} kills of the dump writers left no published dump to verify")
            return 1
        print(f"{KILLS} kills of kiln finish ({partial} of {len(expected)} images published by then, all complete; the rerun "
              f"finished the rest) and {KILLS} of the dump writers ({dumpfiles} published dumps, all verified)")
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
