#!/usr/bin/env python3
"""The browser thin client (client/web/index.html) in a real browser, against the daemon's own frame.

Starts envmapd on a temporary socket, Debian's websockify bridging a loopback port to it and serving
the page, and headless Chromium (SwiftShader WebGL) driven over the DevTools protocol on a pipe
(--remote-debugging-pipe: NUL-separated JSON on fds 3 and 4, so the standard library is enough). For
each pose the page draws the UV buffer it fetched over the WebSocket, and its canvas is compared with
the daemon's own atlas-proj frame of that pose and size, over the mirror's pixels (those the page
drew: it clears to alpha 0): the PSNR must reach 40 dB; so must a refined UV buffer (protocol version
3, max_direction_error 0.1) against the daemon's frame refined alike. Then another client uploads an environment,
and the page must have fetched the atlas again because of the event (its fetch count and generation),
with no pose asked in between (no polling).

Exit status: 0 passed, 1 failed, 77 skipped (no chromium, websockify or GL). Run by ctest (label
browser) with ENVMAPD_BINARY set.
"""

import base64
import json
import math
import os
import pathlib
import socket
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "client" / "python"))
import envmapd_client as ec  # noqa: E402

SKIP = 77
SIZE = (256, 192)
POSES = [
    {"eye": [0.6, 1.2, 3.2], "target": [0, 0, 0], "up": [0, 1, 0], "fov": 50},
    {"eye": [-2.1, 0.4, 1.5], "target": [0, 0, 0], "up": [0, 1, 0], "fov": 45},
    {"eye": [1.0, -1.6, -2.2], "target": [0, 0.1, 0], "up": [0, 1, 0], "fov": 60},
]
MIN_PSNR_DB = 40.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(predicate, what: str, timeout: float = 30.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise TimeoutError(what)


class DevTools:
    """Chromium's DevTools protocol over --remote-debugging-pipe, one page attached (flat sessions)."""

    def __init__(self, chromium: str, profile: str, log):
        to_browser_r, self.to_browser = os.pipe()
        self.from_browser, from_browser_w = os.pipe()
        # The child reads commands on fd 3 and writes answers on fd 4 (kept open: pass_fds=(3, 4)).
        def child_fds():
            os.dup2(to_browser_r, 3)
            os.dup2(from_browser_w, 4)
            os.set_inheritable(3, True)
            os.set_inheritable(4, True)
        self.proc = subprocess.Popen(
            [chromium, "--headless=new", "--remote-debugging-pipe", "--use-angle=swiftshader",
             "--enable-unsafe-swiftshader", "--no-sandbox", "--no-first-run", "--no-default-browser-check",
             "--disable-gpu-driver-bug-workarounds", "--force-color-profile=srgb", f"--user-data-dir={profile}",
             "about:blank"],
            stdout=log, stderr=log, preexec_fn=child_fds, pass_fds=(3, 4))
        os.close(to_browser_r)
        os.close(from_browser_w)
        self.buffer = b""
        self.next_id = 1
        self.session = None

    def call(self, method: str, params=None, timeout: float = 60.0):
        message = {"id": self.next_id, "method": method, "params": params or {}}
        if self.session and not method.startswith("Target."):
            message["sessionId"] = self.session
        self.next_id += 1
        os.write(self.to_browser, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            while b"\0" not in self.buffer:
                if time.monotonic() > deadline:
                    raise TimeoutError(method)
                chunk = os.read(self.from_browser, 1 << 20)
                if not chunk:
                    raise RuntimeError("chromium closed the DevTools pipe")
                self.buffer += chunk
            raw, self.buffer = self.buffer.split(b"\0", 1)
            answer = json.loads(raw)
            if answer.get("id") == message["id"]:
                if "error" in answer:
                    raise RuntimeError(f"{method}: {answer['error']}")
                return answer["result"]

    def open(self, url: str) -> None:
        target = self.call("Target.createTarget", {"url": url})["targetId"]
        self.session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]

    def evaluate(self, expression: str, timeout: float = 60.0):
        r = self.call("Runtime.evaluate", {"expression": expression, "awaitPromise": True, "returnByValue": True},
                      timeout)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expression}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def close(self) -> None:
        try:
            os.write(self.to_browser, json.dumps({"id": 0, "method": "Browser.close"}).encode() + b"\0")
            self.proc.wait(timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()
            self.proc.wait()


def psnr_over_mirror(page: bytes, daemon: bytes):
    """PSNR (dB) of the RGB of the pixels the page drew (alpha 255), and how many there were."""
    squared, count = 0, 0
    for i in range(0, len(page), 4):
        if page[i + 3] != 255:
            continue
        count += 1
        for c in range(3):
            d = page[i + c] - daemon[i + c]
            squared += d * d
    if count == 0:
        return 0.0, 0
    mse = squared / (3 * count)
    return (math.inf if mse == 0 else 10 * math.log10(255 * 255 / mse)), count


def main() -> int:
    binary = os.environ.get("ENVMAPD_BINARY")
    chromium = os.environ.get("CHROMIUM", "/usr/bin/chromium")
    websockify = os.environ.get("WEBSOCKIFY", "/usr/bin/websockify")
    if not binary or not os.access(binary, os.X_OK):
        print("skipped: ENVMAPD_BINARY is not set (ctest sets it)")
        return SKIP
    for tool in (chromium, websockify):
        if not os.access(tool, os.X_OK):
            print(f"skipped: no {tool} (scripts/dev installs chromium and websockify)")
            return SKIP
    with tempfile.TemporaryDirectory(prefix="envmapd-browser-") as tmp:
        sock = os.path.join(tmp, "envmapd.sock")
        log = open(os.path.join(tmp, "log"), "w+")
        procs = []
        devtools = None
        try:
            daemon = subprocess.Popen([binary, "--socket", sock, "--backend", "egl-surfaceless", "--face-size", "128",
                                       "--sphere-triangles", "4000"], stderr=log)
            procs.append(daemon)
            try:
                wait_for(lambda: os.path.exists(sock) or daemon.poll() is not None, "envmapd's socket")
                if daemon.poll() is not None:
                    raise TimeoutError
                ec.Client.connect_unix(sock, timeout=5).close()
            except (TimeoutError, OSError):
                log.seek(0)
                print("skipped: envmapd did not start (no GL?):", log.read()[-400:])
                return SKIP
            port = free_port()
            bridge = subprocess.Popen([websockify, "--web", str(ROOT / "client" / "web"), "--unix-target", sock,
                                       f"127.0.0.1:{port}"], stdout=log, stderr=log)
            procs.append(bridge)

            def bridge_up():
                try:
                    socket.create_connection(("127.0.0.1", port), timeout=1).close()
                    return True
                except OSError:
                    return False
            wait_for(bridge_up, "websockify's port")
            devtools = DevTools(chromium, os.path.join(tmp, "profile"), log)
            w, h = SIZE
            devtools.open(f"http://127.0.0.1:{port}/index.html?size={w}x{h}")
            wait_for(lambda: devtools.evaluate("typeof window.envmapClient === 'object'"), "the page's script")
            devtools.evaluate("window.envmapClient.ready")

            failures = 0
            with ec.Client.connect_unix(sock, timeout=30) as c:
                c.hello("browser_test")
                for pose in POSES:
                    page = base64.b64decode(devtools.evaluate(f"window.envmapClient.render({json.dumps(pose)}, 'proj')"))
                    frame = c.render(ec.Render(eye=tuple(pose["eye"]), target=tuple(pose["target"]),
                                               up=tuple(pose["up"]), vertical_fov_deg=pose["fov"], width=w, height=h,
                                               mode=ec.RenderMode.ATLAS_PROJ))
                    db, pixels = psnr_over_mirror(page, frame.data)
                    ok = pixels > 0.05 * w * h and db >= MIN_PSNR_DB
                    failures += not ok
                    print(f"pose eye={pose['eye']}: {pixels} mirror pixels, PSNR {db:.2f} dB "
                          f"({'ok' if ok else 'FAILED'}, needs >= {MIN_PSNR_DB} dB)")
                affine = base64.b64decode(devtools.evaluate(f"window.envmapClient.render({json.dumps(POSES[0])}, 'affine')"))
                frame = c.render(ec.Render(eye=tuple(POSES[0]["eye"]), vertical_fov_deg=POSES[0]["fov"], width=w,
                                           height=h, mode=ec.RenderMode.ATLAS))
                db, pixels = psnr_over_mirror(affine, frame.data)
                print(f"affine (the paper's UVs) against the daemon's atlas mode: PSNR {db:.2f} dB (reported only)")

                # Refinement (protocol version 3): the page's refined UV buffer, drawn, against the
                # daemon's frame refined to the same bound; the page must also have settled on 3.
                version = devtools.evaluate("window.envmapClient.client.version")
                devtools.evaluate("window.envmapClient.client.refine = 0.1")
                pose = POSES[0]
                refined = base64.b64decode(devtools.evaluate(f"window.envmapClient.render({json.dumps(pose)}, 'proj')"))
                frame = c.render(ec.Render(eye=tuple(pose["eye"]), target=tuple(pose["target"]), up=tuple(pose["up"]),
                                           vertical_fov_deg=pose["fov"], width=w, height=h, mode=ec.RenderMode.ATLAS_PROJ,
                                           quality=ec.RenderQuality.refined(0.1)))
                db, pixels = psnr_over_mirror(refined, frame.data)
                ok = version == 3 and pixels > 0.05 * w * h and db >= MIN_PSNR_DB
                failures += not ok
                print(f"refined to 0.1 texel (version {version}): {pixels} mirror pixels, PSNR {db:.2f} dB "
                      f"({'ok' if ok else 'FAILED'}, needs version 3 and >= {MIN_PSNR_DB} dB)")
                devtools.evaluate("window.envmapClient.client.refine = null")

                # The environment changes under the page: it must refetch the atlas because of the event.
                fetches = devtools.evaluate("window.envmapClient.atlasFetches()")
                generation = devtools.evaluate("window.envmapClient.atlasGeneration()")
                face = bytes([250, 120, 10, 255]) * (128 * 128)
                c.upload_environment(ec.EnvironmentLayout.SIX_FACES,
                                     [ec.EnvironmentImage(ec.ImageFormat.RAW_RGBA8, 128, 128, face)] * 6)
                current = c.get_atlas(ec.ImageFormat.RAW_RGBA8).environment_generation
                try:
                    wait_for(lambda: devtools.evaluate("window.envmapClient.atlasGeneration()") == current,
                             "the page's atlas refetch", timeout=15)
                    refetched = devtools.evaluate("window.envmapClient.atlasFetches()") == fetches + 1
                except TimeoutError:
                    refetched = False
                print(f"environment_changed: atlas generation {generation} -> {current}, refetched once: {refetched}")
                failures += not refetched
            print(f"{len(POSES) + 2 - failures} passed, {failures} failed")
            return 1 if failures else 0
        finally:
            if devtools:
                devtools.close()
            for p in reversed(procs):
                p.terminate()
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()
            log.seek(0)
            tail = log.read()[-3000:]
            if os.environ.get("BROWSER_TEST_VERBOSE"):
                print(tail)


if __name__ == "__main__":
    sys.exit(main())
