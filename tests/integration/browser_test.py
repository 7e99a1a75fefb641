#!/usr/bin/env python3
"""The explorer in a real headless browser: Debian's chromium driven over the
W3C WebDriver protocol (chromedriver, plain HTTP, no client library). It loads
the page from `kiln explore serve`, moves the dump and shell sliders, and
checks the canvas pixels against `kiln explore range` exactly, in single and
side-by-side mode; then the live gallery shows the newest image of every view
and picks up a replaced one. Exits 77 (skipped) without chromium/chromedriver.

Usage: browser_test.py KILN
"""
import json, os, shutil, socket, subprocess, sys, tempfile, time, urllib.error, urllib.request

KILN = sys.argv[1]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
if not CHROMIUM or not DRIVER:
    print("skip: chromium and chromedriver are not installed")
    sys.exit(77)

work = tempfile.mkdtemp(prefix="kiln-browser-")
procs = []


def run(*args):
    subprocess.run([KILN, *args], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(*args):
    p = subprocess.Popen([KILN, "explore", "serve", *args, "--port", "0"], stdout=subprocess.PIPE, text=True)
    procs.append(p)
    line = p.stdout.readline()
    return line.split("serving ")[1].split()[0]


def webdriver(method, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(f"http://127.0.0.1:{driver_port}{path}", data=data, method=method,
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=60) as r:
        return json.loads(r.read())["value"]


def js(script, *args):
    return webdriver("POST", f"/session/{session}/execute/sync", {"script": script, "args": list(args)})


def wait_for(script, expected, what, timeout=20):
    deadline = time.time() + timeout
    value = None
    while time.time() < deadline:
        value = js(script)
        if value == expected:
            return
        time.sleep(0.05)
    raise SystemExit(f"FAIL: {what}: page says {value!r}, expected {expected!r}")


try:
    run("demo", "--out", f"{work}/demo", "--gallery", "--no-movie", "--dumps", "3", "--grid", "24",
        "--image", "64x64", "--bricks", "2x1x1")
    run("explore", "build", f"{work}/demo/dumps", "--view", "star-shells", "--variable", "fuel", "-o", f"{work}/fuel.h5")
    run("explore", "build", f"{work}/demo/dumps", "--view", "star-shells", "--variable", "energy", "--precision", "u16",
        "-o", f"{work}/energy.h5")
    url = start_server(f"{work}/fuel.h5", f"{work}/energy.h5", "--gallery", f"{work}/demo/images")

    # The range API refuses what it cannot serve with 400 and a reason: a
    # dump number that is not a whole 64-bit number (-1 used to wrap), one
    # the file lacks, a shell range out of order.
    def api_error(query):
        try:
            with urllib.request.urlopen(f"{url.rstrip('/')}/api/range?{query}", timeout=30) as r:
                raise SystemExit(f"FAIL: /api/range?{query} answered {r.status}, expected 400")
        except urllib.error.HTTPError as e:
            return e.code, e.read().decode()
    for query, expected in [("file=0&dump=-1&inner=0&outer=0", "expected a whole number"),
                            ("file=0&dump=12abc&inner=0&outer=0", "expected a whole number"),
                            ("file=0&dump=18446744073709551615&inner=0&outer=0", "18446744073709551615"),
                            ("file=0&dump=1&inner=3&outer=1", "shells 3:1")]:
        code, text = api_error(query)
        if code != 400 or expected not in text:
            raise SystemExit(f"FAIL: /api/range?{query}: {code} {text!r}, expected 400 with {expected!r}")
    driver_port = free_port()
    procs.append(subprocess.Popen([DRIVER, f"--port={driver_port}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    for _ in range(100):
        try:
            webdriver("GET", "/status")
            break
        except Exception:
            time.sleep(0.1)
    caps = {"capabilities": {"alwaysMatch": {"goog:chromeOptions": {
        "binary": CHROMIUM, "args": ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"]}}}}
    session = webdriver("POST", "/session", caps)["sessionId"]
    webdriver("POST", f"/session/{session}/url", {"url": url})
    wait_for("return document.body.dataset.state", "ready:0:0:7:2", "first draw (all shells, both variables)")

    checked = 0
    for dump_index, dump, inner, outer in [(1, 1, 2, 5), (2, 2, 0, 0), (0, 0, 3, 7), (2, 2, 6, 6)]:
        # Move the sliders as a person would: set the value, fire "input".
        js("""const [d, i, o] = arguments;
              const fire = (id, v) => { const e = document.getElementById(id); e.value = v;
                                        e.dispatchEvent(new Event('input', {bubbles: true})); };
              fire('outer', 7); fire('inner', 0); fire('dump', d); fire('inner', i); fire('outer', o);""",
           dump_index, inner, outer)
        wait_for("return document.body.dataset.state", f"ready:{dump}:{inner}:{outer}:2", f"dump {dump} shells {inner}:{outer}")
        for k, name in enumerate(["fuel", "energy"]):
            pixels = js("""const c = document.querySelectorAll('canvas')[arguments[0]];
                           return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data);""", k)
            width, height = js("const c = document.querySelectorAll('canvas')[arguments[0]]; return [c.width, c.height];", k)
            ppm = f"{work}/canvas-{name}.ppm"
            with open(ppm, "wb") as f:
                f.write(f"P6 {width} {height} 255\n".encode())
                f.write(bytes(v for i, v in enumerate(pixels) if i % 4 != 3))
            reference = f"{work}/range-{name}.png"
            run("explore", "range", f"{work}/{name}.h5", "--dump", str(dump), "--shells", f"{inner}:{outer}",
                "--out", reference)
            r = subprocess.run([KILN, "compare", reference, ppm, "--tolerance", "0"], capture_output=True, text=True)
            if r.returncode != 0:
                raise SystemExit(f"FAIL: {name} dump {dump} shells {inner}:{outer}: canvas differs: {r.stdout}{r.stderr}")
            checked += 1
    # The inner slider pushes the outer one: they never cross.
    js("""const fire = (id, v) => { const e = document.getElementById(id); e.value = v;
                                    e.dispatchEvent(new Event('input', {bubbles: true})); };
          fire('outer', 3); fire('inner', 5);""")
    wait_for("return document.body.dataset.state", "ready:2:5:5:2", "inner pushed past outer")
    # Single-variable mode.
    js("document.getElementById('sideBySide').click();")
    wait_for("return document.body.dataset.state", "ready:2:5:5:1", "one variable")

    # Live gallery: every view's newest image is shown and loads; a replaced image is picked up.
    # Nine views in the folder (the shell layers went to shells/ by their output pattern).
    wait_for("return document.body.dataset.gallery", "9", "gallery entries")
    wait_for("return Array.from(document.querySelectorAll('#images img')).every(i => i.complete && i.naturalWidth > 0)",
             True, "gallery images loaded")
    before = js("return document.querySelector('figure[data-view=\"star\"] img').getAttribute('src');")
    time.sleep(1.1)
    shutil.copy(f"{work}/demo/images/star-top.000002.png", f"{work}/demo/images/.star.latest.png.tmp")
    os.replace(f"{work}/demo/images/.star.latest.png.tmp", f"{work}/demo/images/star.latest.png")
    wait_for("return document.querySelector('figure[data-view=\"star\"] figcaption').textContent", "star.latest.png",
             "the gallery shows the replaced image")
    after = js("return document.querySelector('figure[data-view=\"star\"] img').getAttribute('src');")
    if before == after:
        raise SystemExit("FAIL: the gallery image URL did not change")
    webdriver("DELETE", f"/session/{session}")
    print(f"explorer in headless chromium: {checked} canvases equal kiln explore range; gallery live")
finally:
    for p in procs:
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=10)
        except Exception:
            p.kill()
    shutil.rmtree(work, ignore_errors=True)
