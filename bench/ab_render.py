#!/usr/bin/env python3
"""Two kiln builds, one set of `kiln render` commands, alternating.

Each round runs every configuration with this build and with a baseline
build (`--baseline OLD/bin/kiln`), one after the other, so the machine's
drift hits both alike; prints per configuration the best frame time of each,
their ratio, and the values each read (`samples_taken`). The scenes are the
peers sweep's (bench/sweep_peers.py): the built-in reference scene's star and
Marschner-Lobb fields at 256^3, thin (opacity x0.05) and sharp (a narrow
opaque band), one brick, one thread.

Usage: bench/ab_render.py --baseline OLD/bin/kiln [--build build] [--rounds 3]
       [--configs star-sharp:3:pre,star-sharp:1:point,...]
"""
import argparse
import json
import pathlib
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
from sweep_peers import SCENES  # noqa: E402  (name: volume, opacity scale, opacity override)

DEFAULT = ("star-sharp:3:pre,star-sharp:1:pre,star-sharp:8:pre,star-thin:3:pre,ml-thin:3:pre,"
           "star-sharp:1:point,star-sharp:3:point")


def render(kiln, scene_file, volume, scale, step, pre):
    cmd = [str(kiln), "render", "--scene", str(scene_file), "--volume", volume, "--opacity-scale", str(scale),
           "--bricks", "1x1x1", "--threads", "1", "--repeat", "3", "--step-cells", step]
    if pre:
        cmd += ["--integration", "pre-integrated"]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"ab_render: {' '.join(cmd)}: exit {out.returncode}\n{out.stderr[-2000:]}")
    line = next(l for l in reversed(out.stdout.strip().splitlines()) if l.startswith("{"))
    d = json.loads(line)
    return d["best_s"], d["samples_taken"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", required=True, help="the other build's bin/kiln")
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--configs", default=DEFAULT, help="SCENE:STEP_CELLS:pre|point, comma-separated")
    a = ap.parse_args()
    builds = {"this": pathlib.Path(a.build) / "bin" / "kiln", "baseline": pathlib.Path(a.baseline)}
    base_scene = json.load(open(ROOT / "scenes" / "reference" / "scene.json"))
    configs = [c.split(":") for c in a.configs.split(",")]
    best, taken = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        scene_files = {}
        for name in {c[0] for c in configs}:
            _, _, opacity = SCENES[name]
            scene = json.loads(json.dumps(base_scene))
            if opacity:
                scene["transfer_function"]["opacity"] = opacity
            scene_files[name] = pathlib.Path(tmp) / f"scene-{name}.json"
            json.dump(scene, open(scene_files[name], "w"))
        for r in range(a.rounds):
            for name, step, kind in configs:
                volume, scale, _ = SCENES[name]
                for build, kiln in builds.items():
                    s, n = render(kiln, scene_files[name], volume, scale, step, kind == "pre")
                    key = (name, step, kind, build)
                    best[key] = min(best.get(key, 1e30), s)
                    taken[key] = n
            print(f"ab_render: round {r + 1} of {a.rounds} done", file=sys.stderr)
    print("| scene | step (cells) | integration | baseline s (values read) | this s (values read) | baseline / this |")
    print("|---|---:|---|---:|---:|---:|")
    for name, step, kind in configs:
        b, t = best[(name, step, kind, "baseline")], best[(name, step, kind, "this")]
        print(f"| {name} | {step} | {kind} | {b:.4f} ({taken[(name, step, kind, 'baseline')]}) | "
              f"{t:.4f} ({taken[(name, step, kind, 'this')]}) | {b / t:.3f}x |")


if __name__ == "__main__":
    main()
