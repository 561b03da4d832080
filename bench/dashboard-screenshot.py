#!/usr/bin/env python3
"""Screenshot of a dashboard page, taken by headless Chromium over its DevTools protocol once
the page has rendered (a page with an open event stream never "loads", so --screenshot alone
catches it empty). Needs Debian's chromium and `pip install websocket-client`.

    bench/dashboard-screenshot.py URL OUT.png [--width 1400] [--height 2000] [--wait 4]

The run or evolution to show goes in the address: URL#run=NAME or URL#evolution=NAME.
"""
import argparse, json, subprocess, tempfile, time, urllib.request, base64, socket, shutil
import websocket

p = argparse.ArgumentParser()
p.add_argument("url")
p.add_argument("out")
p.add_argument("--width", type=int, default=1400)
p.add_argument("--height", type=int, default=2000)
p.add_argument("--wait", type=float, default=4.0, help="seconds after the first render")
a = p.parse_args()

s = socket.socket(); s.bind(("127.0.0.1", 0)); port = s.getsockname()[1]; s.close()
profile = tempfile.mkdtemp(prefix="dirloco-shot-")
chromium = subprocess.Popen(["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                             f"--remote-debugging-port={port}", f"--user-data-dir={profile}",
                             f"--window-size={a.width},{a.height}", "about:blank"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
try:
    for _ in range(100):
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/json/version", timeout=1); break
        except Exception:
            time.sleep(0.2)
    # A blank tab, then navigated: an address given to /json/new would lose its #fragment.
    req = urllib.request.Request(f"http://127.0.0.1:{port}/json/new?about:blank", method="PUT")
    target = json.load(urllib.request.urlopen(req))
    ws = websocket.create_connection(target["webSocketDebuggerUrl"], suppress_origin=True)
    n = 0
    def call(method, **params):
        global n
        n += 1
        ws.send(json.dumps({"id": n, "method": method, "params": params}))
        while True:
            m = json.loads(ws.recv())
            if m.get("id") == n:
                return m.get("result", {})
    call("Emulation.setDeviceMetricsOverride", width=a.width, height=a.height, deviceScaleFactor=1, mobile=False)
    call("Page.navigate", url=a.url)
    for _ in range(300):
        v = call("Runtime.evaluate", expression="Number(document.body.dataset.updates)", returnByValue=True)
        if v.get("result", {}).get("value", 0) >= 1:
            break
        time.sleep(0.2)
    time.sleep(a.wait)
    shot = call("Page.captureScreenshot", format="png")
    open(a.out, "wb").write(base64.b64decode(shot["data"]))
    print(f"wrote {a.out}")
finally:
    chromium.kill()
    shutil.rmtree(profile, ignore_errors=True)
