#!/usr/bin/env python3
"""The browser thin client (client/web/index.html) in a real browser, against the converged ray trace.

Starts envmapd on a temporary socket, Debian's websockify bridging a loopback port to it and serving
the page, and headless Chromium (SwiftShader WebGL) driven over the DevTools protocol on a pipe
(--remote-debugging-pipe: NUL-separated JSON on fds 3 and 4, so the standard library is enough). The
page runs at its defaults (UV buffers refined to 0.1 texel, 2x2 supersampling, the atlas's mip levels
where WebGL 2 has them, anisotropic filtering, the environment drawn behind the mirror). Checks:

- the built-in room, three poses: the page's mirror against the daemon's atlas-proj frame of the
  same pose, size and refinement, over the mirror's pixels (drawn without the environment, the page
  leaves alpha 0 elsewhere); the whole frame against the ray trace is reported (get_uvs has no box
  projection, so the mirror lacks the room's parallax there);
- an environment at infinity (six distinct faces, no room), three poses: the whole frame, sky and
  mirror, against the daemon's ray trace at 4x4 rays a pixel (the converged reference);
- refine 0 against the daemon's unrefined frame; an environment upload makes the page refetch the
  atlas because of the event, with no pose asked in between (no polling);
- the daemon restarts behind websockify: the page reconnects by itself, says so (the
  envmapd-connection event and #status), refetches the atlas and draws again.

Every daemon frame names its mode, refinement, filter and box projection, so that the daemon's
defaults may change without moving the references. Exit status: 0 passed, 1 failed, 77 skipped (no
chromium, websockify or GL). Run by ctest (label browser) with ENVMAPD_BINARY set. A skip is ctest's
"not run", which scripts/check_skips.py fails in CI; with ENVMAP_CI=1 (scripts/dev test) what would
skip fails here already.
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
CI = os.environ.get("ENVMAP_CI") == "1"
SIZE = (256, 192)
FACE_SIZE = 128
REFINE = 0.1
REFERENCE_SAMPLES = 4
# BROWSER_TEST_DAEMON_OPTIONS adds envmapd options (e.g. "--mipmaps"), to measure what they pay.
DAEMON_OPTIONS = os.environ.get("BROWSER_TEST_DAEMON_OPTIONS", "").split()
POSES = [
    {"eye": [0.6, 1.2, 3.2], "target": [0, 0, 0], "up": [0, 1, 0], "fov": 50},
    {"eye": [-2.1, 0.4, 1.5], "target": [0, 0, 0], "up": [0, 1, 0], "fov": 45},
    {"eye": [1.0, -1.6, -2.2], "target": [0, 0.1, 0], "up": [0, 1, 0], "fov": 60},
]
# Thresholds a little under what SwiftShader's page measures against llvmpipe's daemon (Debian 12,
# Chromium 156, Mesa 22.3.6): the room's mirror against the daemon's 2x2 atlas-proj frame 39.96,
# 44.43, 41.67 dB (unrefined 39.76); the whole frame at infinity against the 4x4 ray trace 41.64,
# 39.73, 44.17 dB, where the daemon's own refined atlas-proj frame supersampled 4x4 reaches 41.86,
# 39.91, 44.56 (the second pose's rim, a moire of the faces' waves, is the method's limit there).
# Without supersampling the page measures 39.10, 37.96, 40.39 and without anisotropic filtering
# 39.75, 38.57, 41.70: each crosses MIN_WHOLE_DB.
MIN_MIRROR_DB = 39.0
MIN_WHOLE_DB = 39.2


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


def psnr(page: bytes, reference: bytes, mirror_only: bool):
    """PSNR (dB) of the RGB of the page against the reference, over every pixel or only over those the
    page drew in full (alpha 255: drawn without the environment, the mirror), and how many."""
    squared, count = 0, 0
    for i in range(0, len(page), 4):
        if mirror_only and page[i + 3] != 255:
            continue
        count += 1
        for c in range(3):
            d = page[i + c] - reference[i + c]
            squared += d * d
    if count == 0:
        return 0.0, 0
    mse = squared / (3 * count)
    return (math.inf if mse == 0 else 10 * math.log10(255 * 255 / mse)), count


def box_filter(image: bytes, width: int, height: int, n: int) -> bytes:
    """An RGBA image of width·n x height·n pixels averaged down n x n (rounded): a supersampled frame."""
    out = bytearray(width * height * 4)
    row = width * n * 4
    for y in range(height):
        for x in range(width):
            for c in range(4):
                total = sum(image[(y * n + j) * row + (x * n + i) * 4 + c] for j in range(n) for i in range(n))
                out[(y * width + x) * 4 + c] = (total + n * n // 2) // (n * n)
    return bytes(out)


def distinct_faces(size: int):
    """Six faces of distinct colours with smooth detail (waves a few texels long, each face its own),
    so that a misplaced face, a wrong orientation or a blur each cost decibels."""
    faces = []
    for f in range(6):
        base = [(200, 60, 40), (40, 170, 70), (50, 80, 210), (210, 190, 50), (170, 60, 190), (60, 190, 200)][f]
        px = bytearray(size * size * 4)
        for y in range(size):
            for x in range(size):
                wave = math.sin(2 * math.pi * (x * (f + 2) + y * 3) / (5.0 * size / 16)) * math.cos(
                    2 * math.pi * (y * (f + 1) - x) / (7.0 * size / 16))
                i = 4 * (y * size + x)
                for c in range(3):
                    px[i + c] = max(0, min(255, int(base[c] + 50 * wave + 25 * (c - 1) * (x - y) / size)))
                px[i + 3] = 255
        faces.append(ec.EnvironmentImage(ec.ImageFormat.RAW_RGBA8, size, size, bytes(px)))
    return faces


def start_daemon(binary: str, sock: str, log):
    """envmapd on `sock`, once it answers; None when it does not start (no GL)."""
    daemon = subprocess.Popen([binary, "--socket", sock, "--backend", "egl-surfaceless", "--face-size", str(FACE_SIZE),
                               "--sphere-triangles", "4000", *DAEMON_OPTIONS], stderr=log)
    try:
        wait_for(lambda: os.path.exists(sock) or daemon.poll() is not None, "envmapd's socket")
        if daemon.poll() is not None:
            raise TimeoutError
        ec.Client.connect_unix(sock, timeout=5).close()
    except (TimeoutError, OSError):
        daemon.kill()
        daemon.wait()
        return None
    return daemon


def stop(proc) -> None:
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


class Checks:
    def __init__(self):
        self.passed = self.failed = 0

    def check(self, ok: bool, line: str) -> None:
        self.passed += ok
        self.failed += not ok
        print(f"{line} ({'ok' if ok else 'FAILED'})", flush=True)


def missing(reason: str) -> int:
    """Something the test needs is not here: exit 77 (skipped), or 1 under ENVMAP_CI=1."""
    if CI:
        print(f"failed: {reason} (ENVMAP_CI=1: nothing may be missing)")
        return 1
    print(f"skipped: {reason}")
    return SKIP


def main() -> int:
    binary = os.environ.get("ENVMAPD_BINARY")
    chromium = os.environ.get("CHROMIUM", "/usr/bin/chromium")
    websockify = os.environ.get("WEBSOCKIFY", "/usr/bin/websockify")
    if not binary or not os.access(binary, os.X_OK):
        return missing("ENVMAPD_BINARY is not set (ctest sets it)")
    for tool in (chromium, websockify):
        if not os.access(tool, os.X_OK):
            return missing(f"no {tool} (scripts/dev installs chromium and websockify)")
    with tempfile.TemporaryDirectory(prefix="envmapd-browser-") as tmp:
        sock = os.path.join(tmp, "envmapd.sock")
        log = open(os.path.join(tmp, "log"), "w+")
        procs = []
        devtools = None
        try:
            daemon = start_daemon(binary, sock, log)
            if daemon is None:
                log.seek(0)
                return missing("envmapd did not start (no GL?): " + log.read()[-400:])
            procs.append(daemon)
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
            # BROWSER_TEST_QUERY adds page parameters (e.g. "ss=1&mips=0"), to measure what each setting pays.
            extra = os.environ.get("BROWSER_TEST_QUERY", "")
            devtools.open(f"http://127.0.0.1:{port}/index.html?size={w}x{h}" + (f"&{extra}" if extra else ""))
            wait_for(lambda: devtools.evaluate("typeof window.envmapClient === 'object'"), "the page's script")
            devtools.evaluate("window.envmapClient.ready")
            checks = Checks()

            def page_render(pose, mode="proj", background=True) -> bytes:
                options = json.dumps({"background": background})
                return base64.b64decode(devtools.evaluate(
                    f"window.envmapClient.render({json.dumps(pose)}, '{mode}', {options})"))

            def daemon_frame(c, pose, mode=ec.RenderMode.ATLAS_PROJ, refine=REFINE, samples=0, n=1) -> bytes:
                # Every knob named: the daemon's own defaults may change (quality presets). n > 1: drawn
                # at n times the size and box-filtered down here, as the page supersamples.
                quality = (ec.RenderQuality(reference_samples=samples) if mode == ec.RenderMode.RAYTRACE else
                           ec.RenderQuality.refined(refine, texture_filter=ec.TextureFilter.BILINEAR))
                frame = c.render(ec.Render(eye=tuple(pose["eye"]), target=tuple(pose["target"]), up=tuple(pose["up"]),
                                           vertical_fov_deg=pose["fov"], width=w * n, height=h * n, mode=mode,
                                           box_projection=False, quality=quality)).data
                return frame if n == 1 else box_filter(frame, w, h, n)

            with ec.Client.connect_unix(sock, timeout=60) as c:
                c.hello("browser_test")
                page_render(POSES[0])
                quality = devtools.evaluate("window.envmapClient.quality()")
                print(f"the page draws with {quality}")
                version = devtools.evaluate("window.envmapClient.client.version")
                checks.check(quality["refine"] == REFINE and version == 3,
                             f"UV buffers refined to {REFINE} texel by default on protocol version 3")

                # The built-in room. Over the mirror, the page's refined buffer drawn supersampled
                # against the daemon's atlas-proj frame refined alike (bilinear, drawn 2x2 and box-filtered).
                for pose in POSES:
                    db, pixels = psnr(page_render(pose, background=False), daemon_frame(c, pose, n=2), mirror_only=True)
                    checks.check(pixels > 0.05 * w * h and db >= MIN_MIRROR_DB,
                                 f"room, eye={pose['eye']}: {pixels} mirror pixels against the daemon's atlas-proj "
                                 f"frame, PSNR {db:.2f} dB (needs >= {MIN_MIRROR_DB})")
                    # The whole frame against the converged ray trace: the walls match, but get_uvs
                    # has no box projection, so the mirror shows the room without parallax.
                    reference = daemon_frame(c, pose, ec.RenderMode.RAYTRACE, samples=REFERENCE_SAMPLES)
                    db, _ = psnr(page_render(pose), reference, mirror_only=False)
                    print(f"room, eye={pose['eye']}: whole frame against the {REFERENCE_SAMPLES}x{REFERENCE_SAMPLES} "
                          f"ray trace, PSNR {db:.2f} dB (reported only: no box projection in get_uvs)")
                affine = page_render(POSES[0], "affine", background=False)
                db, _ = psnr(affine, daemon_frame(c, POSES[0], ec.RenderMode.ATLAS), mirror_only=True)
                print(f"affine (the paper's UVs) against the daemon's atlas mode: PSNR {db:.2f} dB (reported only)")
                # refine=0 (unrefined buffers) against the daemon's unrefined frame.
                devtools.evaluate("window.envmapClient.client.refine = 0")
                db, pixels = psnr(page_render(POSES[0], background=False), daemon_frame(c, POSES[0], refine=0.0, n=2),
                                  mirror_only=True)
                checks.check(pixels > 0.05 * w * h and db >= MIN_MIRROR_DB,
                             f"unrefined (refine 0): PSNR {db:.2f} dB against the daemon's unrefined frame "
                             f"(needs >= {MIN_MIRROR_DB})")
                devtools.evaluate(f"window.envmapClient.client.refine = {REFINE}")

                # The environment changes under the page: it must refetch the atlas because of the event.
                fetches = devtools.evaluate("window.envmapClient.atlasFetches()")
                generation = devtools.evaluate("window.envmapClient.atlasGeneration()")
                face = bytes([250, 120, 10, 255]) * (FACE_SIZE * FACE_SIZE)
                c.upload_environment(ec.EnvironmentLayout.SIX_FACES,
                                     [ec.EnvironmentImage(ec.ImageFormat.RAW_RGBA8, FACE_SIZE, FACE_SIZE, face)] * 6)
                current = c.get_atlas(ec.ImageFormat.RAW_RGBA8).environment_generation
                try:
                    wait_for(lambda: devtools.evaluate("window.envmapClient.atlasGeneration()") == current,
                             "the page's atlas refetch", timeout=15)
                    refetched = devtools.evaluate("window.envmapClient.atlasFetches()") == fetches + 1
                except TimeoutError:
                    refetched = False
                checks.check(refetched,
                             f"environment_changed: atlas generation {generation} -> {current}, refetched once")

                # An environment at infinity (six distinct faces, no room): the whole frame, sky and
                # mirror, against the converged ray trace; and against the daemon's atlas-proj frame.
                c.select_scene(ec.ObjectKind.UV_SPHERE, [32, 64, 1.0], room=ec.RoomKind.NONE)
                c.upload_environment(ec.EnvironmentLayout.SIX_FACES, distinct_faces(FACE_SIZE))
                current = c.get_atlas(ec.ImageFormat.RAW_RGBA8).environment_generation
                wait_for(lambda: devtools.evaluate("window.envmapClient.atlasGeneration()") == current,
                         "the page's atlas refetch", timeout=15)
                devtools.evaluate("window.envmapClient.client.roomHalfSize = null")
                for pose in POSES:
                    page = page_render(pose)
                    db, _ = psnr(page, daemon_frame(c, pose, ec.RenderMode.RAYTRACE, samples=REFERENCE_SAMPLES),
                                 mirror_only=False)
                    checks.check(db >= MIN_WHOLE_DB, f"at infinity, eye={pose['eye']}: whole frame against the "
                                 f"{REFERENCE_SAMPLES}x{REFERENCE_SAMPLES} ray trace, PSNR {db:.2f} dB "
                                 f"(needs >= {MIN_WHOLE_DB})")
                    frame = daemon_frame(c, pose, n=2)
                    db, _ = psnr(page, frame, mirror_only=False)
                    mirror_db, _ = psnr(page_render(pose, background=False), frame, mirror_only=True)
                    print(f"at infinity, eye={pose['eye']}: against the daemon's atlas-proj frame (2x2), whole frame "
                          f"{db:.2f} dB, mirror {mirror_db:.2f} dB (reported only)")

            # The daemon restarts behind websockify: the page reconnects by itself, says so, and draws.
            devtools.evaluate("window.testStates = []; window.addEventListener('envmapd-connection', "
                              "(e) => window.testStates.push(e.detail.state)); true")
            connections = devtools.evaluate("window.envmapClient.connections()")
            fetches = devtools.evaluate("window.envmapClient.atlasFetches()")
            stop(daemon)
            procs.remove(daemon)
            daemon = start_daemon(binary, sock, log)
            if daemon is None:
                raise RuntimeError("envmapd did not start again")
            procs.append(daemon)
            try:
                wait_for(lambda: devtools.evaluate("window.envmapClient.connections()") == connections + 1,
                         "the page's reconnect", timeout=30)
                reconnected = True
            except TimeoutError:
                reconnected = False
            states = devtools.evaluate("window.testStates")
            shown = devtools.evaluate("document.getElementById('status').dataset.state")
            refetched = devtools.evaluate("window.envmapClient.atlasFetches()") > fetches
            checks.check(reconnected and "reconnecting" in states and states[-1] == "connected" and shown == "connected"
                         and refetched, f"daemon restarted: reconnected {reconnected}, events {states}, status "
                         f"{shown!r}, atlas refetched {refetched}")
            devtools.evaluate("window.envmapClient.client.roomHalfSize = 4")
            with ec.Client.connect_unix(sock, timeout=60) as c:
                c.hello("browser_test")
                page = page_render(POSES[0], background=False)
                db, pixels = psnr(page, daemon_frame(c, POSES[0], n=2), mirror_only=True)
                checks.check(pixels > 0.05 * w * h and db >= MIN_MIRROR_DB,
                             f"after the restart: PSNR {db:.2f} dB against the new daemon's frame "
                             f"(needs >= {MIN_MIRROR_DB})")
            print(f"{checks.passed} passed, {checks.failed} failed")
            return 1 if checks.failed else 0
        finally:
            if devtools:
                devtools.close()
            for p in reversed(procs):
                stop(p)
            log.seek(0)
            tail = log.read()[-3000:]
            if os.environ.get("BROWSER_TEST_VERBOSE"):
                print(tail)


if __name__ == "__main__":
    sys.exit(main())
