#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The package check: every file the build takes from the system must come
from a Debian package that a fresh machine gets from kiln.sh's package list.

It lists
  - every CMake file a fresh configure loads (package config and target files),
  - every file those files name (imported targets' libraries, programs and
    include folders: what CMake checks exists, e.g. OpenImageIO::iconvert's
    /usr/bin/iconvert),
  - every system header and library the build's objects depend on
    (ninja -t deps of a built tree),
maps each to its Debian package (dpkg -S), and fails, naming the file and the
package, when a package is outside the closure of kiln.sh's list under
Depends and Pre-Depends (Recommends are not installed), less the packages
every Debian system has (Essential: yes).

Usage: scripts/check_packages.py BUILD_DIR    (a configured and built tree)
"""
import json
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SYSTEM = re.compile(r"(?<![\w.-])(/(?:usr|lib|lib64|etc|opt)/[^\s;\"'()<>$]+)")


def sh(*args, check=True, **kw):
    return subprocess.run(args, check=check, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw).stdout


def kiln_packages():
    return sh(os.path.join(ROOT, "kiln.sh"), "packages").split()


def closure(packages):
    out = sh("apt-cache", "depends", "--recurse", "--no-recommends", "--no-suggests", "--no-conflicts",
             "--no-breaks", "--no-replaces", "--no-enhances", *packages)
    names = set()
    for line in out.splitlines():
        line = line.strip()
        if not line:
            continue
        if ":" in line:  # "Depends: libfoo" / "PreDepends: |libbar"
            name = line.split(":", 1)[1].strip()
        else:
            name = line
        name = name.lstrip("|").strip().strip("<>")
        if name:
            names.add(name.split(":")[0])  # drop an :amd64 qualifier
    essential = sh("dpkg-query", "-W", "-f=${Package} ${Essential}\n")
    names |= {l.split()[0] for l in essential.splitlines() if l.endswith(" yes")}
    return names


def configure_files(build_dir):
    """The files a fresh configure loads, and the system paths they name."""
    with tempfile.TemporaryDirectory(prefix="kiln-pkgcheck-") as tmp:
        trace = os.path.join(tmp, "trace.json")
        args = ["cmake", "-S", ROOT, "-B", os.path.join(tmp, "b"), "-G", "Ninja", "--trace-format=json-v1",
                "--trace-expand", f"--trace-redirect={trace}"]
        # The same options as the tree being checked.
        cache = os.path.join(build_dir, "CMakeCache.txt")
        if os.path.exists(cache):
            for line in open(cache):
                m = re.match(r"^(KILN_[A-Z_]+):BOOL=(ON|OFF)$", line.strip())
                if m:
                    args.append(f"-D{m.group(1)}={m.group(2)}")
        r = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if r.returncode != 0:
            sys.stderr.write(r.stderr[-4000:])
            raise SystemExit("check_packages: configure failed (see above): a package is missing")
        loaded, named = set(), set()
        for line in open(trace):
            try:
                entry = json.loads(line)
            except ValueError:
                continue
            f = entry.get("file")
            if f and not f.startswith(ROOT) and not f.startswith(tmp):
                loaded.add(f)
            # Paths that imported targets carry (libraries, programs, include
            # folders), and the files CMake checks exist for them.
            cmd, args = entry.get("cmd", "").lower(), entry.get("args", [])
            targetish = cmd in ("set_target_properties", "set_property", "target_link_libraries",
                                "target_include_directories", "add_library", "add_executable")
            checks = cmd == "list" and any("import_check_files" in a.lower() for a in args)
            if targetish or checks:
                for arg in args:
                    for m in SYSTEM.finditer(arg):
                        named.add(m.group(1).rstrip("/.,"))
        return loaded, named


def build_dependencies(build_dir):
    out = sh("ninja", "-C", build_dir, "-t", "deps", check=False)
    files = set()
    for line in out.splitlines():
        path = line.strip()
        if path.startswith("/") and not path.startswith(ROOT) and not path.startswith(os.path.abspath(build_dir)):
            files.add(path)
    # The shared libraries the programs load.
    for dirpath, _, names in os.walk(build_dir):
        for n in names:
            p = os.path.join(dirpath, n)
            if n.startswith("kiln") and os.access(p, os.X_OK) and os.path.isfile(p) and "." not in n:
                for line in sh("ldd", p, check=False).splitlines():
                    m = re.search(r"=> (/\S+)", line)
                    if m:
                        files.add(m.group(1))
    return files


def owners(paths):
    """Debian package of each existing path (merged /usr spelled both ways)."""
    owner = {}
    candidates = {}
    for p in paths:
        if not os.path.exists(p):
            continue
        real = os.path.realpath(p)
        forms = {p, real}
        for f in list(forms):
            if f.startswith("/usr/lib/") or f.startswith("/usr/bin/") or f.startswith("/usr/sbin/"):
                forms.add(f[4:])
            elif f.startswith("/lib/") or f.startswith("/bin/") or f.startswith("/sbin/"):
                forms.add("/usr" + f)
        candidates[p] = forms
    queries = sorted({f for forms in candidates.values() for f in forms})
    found = {}
    for i in range(0, len(queries), 200):
        r = subprocess.run(["dpkg", "-S", *queries[i:i + 200]], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                           text=True)
        for line in r.stdout.splitlines():
            if ": " not in line:
                continue
            pkgs, path = line.split(": ", 1)
            if pkgs.startswith("diversion by"):
                continue
            found[path.strip()] = [x.strip().split(":")[0] for x in pkgs.split(",")]
    for p, forms in candidates.items():
        for f in forms:
            if f in found:
                owner[p] = found[f]
                break
    return owner


def main():
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    build_dir = os.path.abspath(sys.argv[1])
    listed = kiln_packages()
    allowed = closure(listed)
    loaded, named = configure_files(build_dir)
    built = build_dependencies(build_dir)
    paths = loaded | named | built
    owner = owners(paths)
    outside = {}
    for path, pkgs in owner.items():
        if not any(p in allowed for p in pkgs):
            outside.setdefault(" or ".join(pkgs), []).append(path)
    used = {p for pkgs in owner.values() for p in pkgs}
    if outside:
        print("check_packages: the build needs files of packages kiln.sh does not install "
              "(neither listed nor a dependency of one listed):")
        for pkg, files in sorted(outside.items()):
            print(f"  {pkg}: {', '.join(sorted(files)[:3])}{' ...' if len(files) > 3 else ''}")
        print("add them to PACKAGES in kiln.sh")
        return 1
    print(f"check_packages: {len(owner)} system files of {len(used)} packages (configure: {len(loaded)} CMake files, "
          f"{len(named)} paths they name; build: {len(built)} headers and libraries), all from kiln.sh's "
          f"{len(listed)} packages and their dependencies")
    return 0


if __name__ == "__main__":
    sys.exit(main())
