#!/usr/bin/env python3
"""Time at equal error on the reference scene (256^3 cells, 512^2, one brick): kiln at fixed
steps, with an error budget and pre-integrated, and the peers of ../shared/bench/peers (VTK's
fixed-point mapper, the plain C caster, yt) at their own settings, in one run, every image
measured against the same reference with the same metric.

The reference is kiln's converged render of the same cells (point-sampled, 1/32 cell, float EXR).
The metric is the RMSE of the premultiplied RGB over a black background (the peers write 8-bit
RGB PNGs over black, so alpha cannot be compared, and their 8-bit rounding alone is ~1.1e-3
RMSE). Times are best-of-N render times reported by each tool (kiln: `kiln render --repeat`;
the peers: their own JSON), all with the same thread count.

Usage: bench/sweep_peers.py [--build build] [--threads 1] [--scenes star-thin,ml-thin,star-sharp]
       [--out DIR] [--repeat 3]
Needs the peers' environment (bash ../shared/bench/peers/setup.sh; its Python has VTK, yt, numpy,
pillow; OpenEXR is added here) and its volumes ($KILN_PEERS_WORK/data); without VTK or yt, those
rows are left out and said so. Prints a Markdown table and writes sweep.json into --out.
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
PEERS = (ROOT / ".." / "shared" / "bench" / "peers").resolve()
WORK = pathlib.Path(os.environ.get("KILN_PEERS_WORK", "/tmp/kiln-peers"))
PY = WORK / "venv" / "bin" / "python"

SCENES = {  # name: (volume, opacity scale, transfer-function opacity override)
    "star-thin": ("star", 0.05, None),
    "ml-thin": ("ml", 0.05, None),
    # A narrow opaque band around the middle value: an isosurface-like peak.
    "star-sharp": ("star", 1.0, {"f": [0, 0.47, 0.5, 0.53, 1], "a": [0, 0, 0.8, 0, 0]}),
}


def run(cmd, env=None):
    out = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))}: exit {out.returncode}\n{out.stderr[-2000:]}")
    return out.stdout


def last_json(text):
    for line in reversed(text.strip().splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    raise RuntimeError(f"no JSON line in: {text[-500:]}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--scenes", default=",".join(SCENES))
    ap.add_argument("--out", default="/tmp/kiln-sweep")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    if not PY.exists():
        sys.exit(f"sweep_peers: no peers environment at {WORK}/venv: run bash {PEERS}/setup.sh")
    if subprocess.run([PY, "-c", "import OpenEXR"], capture_output=True).returncode != 0:
        run([WORK / "venv" / "bin" / "pip", "install", "-q", "OpenEXR"])
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    kiln = pathlib.Path(a.build) / "bin" / "kiln"
    base_scene = json.load(open(PEERS.parent / "scene.json"))
    results = []
    for name in a.scenes.split(","):
        volume, scale, opacity = SCENES[name]
        raw = WORK / "data" / f"{volume}_{base_scene['volumes']['N']}.raw"
        if not raw.exists():
            sys.exit(f"sweep_peers: {raw} missing: run {PY} {PEERS.parent}/gen_volumes.py")
        scene = json.loads(json.dumps(base_scene))
        if opacity:
            scene["transfer_function"]["opacity"] = opacity
        scene_file = out / f"scene-{name}.json"
        json.dump(scene, open(scene_file, "w"), indent=1)

        def kiln_point(label, extra, repeat=a.repeat):
            image = out / f"kiln-{name}-{label}.exr"
            text = run([kiln, "render", "--scene", scene_file, "--volume", raw, "--opacity-scale", str(scale),
                        "--bricks", "1x1x1", "--threads", str(a.threads), "--repeat", str(repeat), "--image", image]
                       + extra)
            return {"tool": "kiln", "setting": label, "seconds": last_json(text)["best_s"], "image": str(image)}

        print(f"{name}: reference (kiln, 1/32 cell)...", file=sys.stderr)
        reference = kiln_point("reference", ["--step-cells", "0.03125"], repeat=1)["image"]
        points = []
        for step in ["8", "6", "4", "3", "2", "1", "0.5", "0.25", "0.125"]:
            points.append(kiln_point(f"fixed {step} cell", ["--step-cells", step]))
            points.append(kiln_point(f"pre-integrated {step} cell",
                                     ["--step-cells", step, "--integration", "pre-integrated"]))
        for budget in ["0.03", "0.01", "0.003", "0.001"]:
            points.append(kiln_point(f"budget {budget} (lattice 1/4 cell)",
                                     ["--step-cells", "0.25", "--max-error", budget]))
        env = dict(os.environ, KILN_SCENE=str(scene_file), ALPHA_SCALE=str(scale), KILN_PEERS_WORK=str(WORK),
                   PYTHONPATH=str(PEERS))
        peers = [("VTK fixed-point", [PY, PEERS / "render_vtk.py", "fixed", volume, str(a.threads), str(a.repeat)]),
                 ("yt (2 samples/cell)", [PY, PEERS / "render_yt.py", volume, str(a.threads), "1"]),
                 ("C caster (ERT on)", [PY, PEERS / "run_ref.py", volume, str(a.threads), "1", str(a.repeat)])]
        for label, cmd in peers:
            if opacity and label.startswith("C caster"):
                print(f"{name}: {label} left out: its transfer function is compiled in", file=sys.stderr)
                continue
            print(f"{name}: {label}...", file=sys.stderr)
            try:
                d = last_json(run(cmd, env))
            except RuntimeError as e:
                print(f"{name}: {label} left out: {str(e).splitlines()[0]}", file=sys.stderr)
                continue
            times = d.get("times_s") or [d.get("best_s", 0)]
            points.append({"tool": label, "setting": "its own (scene step 1/2 cell)", "seconds": min(times),
                           "image": str(WORK / "out" / d["image"])})
        measure = subprocess.run([PY, "-c", MEASURE, reference] + [p["image"] for p in points],
                                 capture_output=True, text=True)
        if measure.returncode != 0:
            sys.exit(f"sweep_peers: measuring failed: {measure.stderr[-1500:]}")
        for p, e in zip(points, json.loads(measure.stdout)):
            p.update(scene=name, rmse=e)
            results.append(p)
    json.dump(results, open(out / "sweep.json", "w"), indent=1)
    print_table(results)


# Run in the peers' Python (numpy, pillow, OpenEXR): RMSE of premultiplied RGB over black.
MEASURE = r"""
import sys, json, numpy as np, OpenEXR
from PIL import Image
def load(path):
    if path.endswith('.exr'):
        px = OpenEXR.File(path).channels()['RGBA'].pixels.astype(np.float64)
        return px[..., :3]                     # premultiplied: over black, RGB as is
    return np.asarray(Image.open(path).convert('RGB'), dtype=np.float64) / 255.0
ref = load(sys.argv[1])
print(json.dumps([float(np.sqrt(np.mean((load(p) - ref) ** 2))) for p in sys.argv[2:]]))
"""


def print_table(results):
    print("| scene | tool | setting | s / frame | RMSE vs kiln converged (RGB over black) |")
    print("|---|---|---|---:|---:|")
    for r in results:
        print(f"| {r['scene']} | {r['tool']} | {r['setting']} | {r['seconds']:.3f} | {r['rmse']:.2e} |")
    # Time at equal error: for each peer, the fastest kiln point at least as accurate.
    print("\n| scene | peer | peer s (RMSE) | fastest kiln at <= that RMSE | kiln s | peer / kiln |")
    print("|---|---|---:|---|---:|---:|")
    for r in results:
        if r["tool"] == "kiln":
            continue
        better = [k for k in results if k["scene"] == r["scene"] and k["tool"] == "kiln" and k["rmse"] <= r["rmse"]]
        if not better:
            print(f"| {r['scene']} | {r['tool']} | {r['seconds']:.3f} ({r['rmse']:.2e}) | none | - | - |")
            continue
        k = min(better, key=lambda k: k["seconds"])
        print(f"| {r['scene']} | {r['tool']} | {r['seconds']:.3f} ({r['rmse']:.2e}) | {k['setting']} "
              f"({k['rmse']:.2e}) | {k['seconds']:.3f} | {r['seconds'] / k['seconds']:.1f}x |")


if __name__ == "__main__":
    main()
