# SPDX-License-Identifier: Apache-2.0
"""Whole processes timed as a user runs them: wall time and peak resident
memory of each child, best or median of repeats. Shared by the bench scripts
that measure kiln's commands end to end.

The peak memory comes from GNU time (/usr/bin/time, Debian's `time`
package): a child forked from Python starts with Python's pages counted in
its ru_maxrss (about 15 MB here), which would hide what kiln itself uses."""
import os
import statistics
import subprocess
import tempfile
import time

GNU_TIME = "/usr/bin/time" if os.access("/usr/bin/time", os.X_OK) else None


def run_once(argv, env=None, cwd=None):
    """(seconds, peak RSS in MB, stdout) of one run; raises on failure."""
    argv = [str(a) for a in argv]
    with tempfile.NamedTemporaryFile("r", prefix="kiln-rss-") as rss_file:
        wrapped = [GNU_TIME, "-f", "%M", "-o", rss_file.name] + argv if GNU_TIME else argv
        t0 = time.perf_counter()
        p = subprocess.Popen(wrapped, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env, cwd=cwd)
        out = p.stdout.read()
        _, status, usage = os.wait4(p.pid, 0)
        seconds = time.perf_counter() - t0
        code = os.waitstatus_to_exitcode(status)
        if code != 0:
            raise RuntimeError(f"{' '.join(argv)} exited {code}:\n{out.decode(errors='replace')}")
        kib = float(rss_file.read().strip().splitlines()[-1]) if GNU_TIME else usage.ru_maxrss
    return seconds, kib / 1024.0, out.decode(errors="replace")


def note():
    """A line saying how memory was measured."""
    if GNU_TIME:
        return "peak RSS from GNU time"
    return "peak RSS from wait4, Python's own ~15 MB included (install Debian's 'time' for exact figures)"


def run_repeated(argv, repeats, env=None, cwd=None):
    """(median seconds, best seconds, peak RSS MB, last stdout) over repeats."""
    times, rss, out = [], 0.0, ""
    for _ in range(repeats):
        s, m, out = run_once(argv, env, cwd)
        times.append(s)
        rss = max(rss, m)
    return statistics.median(times), min(times), rss, out


def one_core_env():
    """The environment of a run pinned to one thread (the caller pins the CPU)."""
    env = dict(os.environ)
    env["OMP_NUM_THREADS"] = "1"
    return env


def pinned(argv):
    """argv run on CPU 0 only, so 'per core' means one core."""
    return ["taskset", "-c", "0"] + [str(a) for a in argv]
