"""The saved state across a SIGKILL: a daemon with --state-dir is given a mesh, a scene naming it and
an uploaded environment, is killed with SIGKILL, and the daemon started again on the same directory
serves the same atlas (the environment as uploaded) and the same mirror, before any client sets them.
A mesh kept with keep_mesh keeps its id. A corrupt state file is moved aside and the daemon starts on its configured scene.

ENVMAPD_STATE_FIGURES=1 also measures the restore of a 64 MiB mesh with a 2048x2048 environment (slow
under the sanitizers; the figures go to docs/state.md)."""

import os
import re
import signal
import struct
import tempfile
import time
import zlib

import pytest

import hostile
from hostile import ec


def png(width: int, height: int, rgb) -> bytes:
    """A plain RGB PNG of one colour, with a gradient so that faces differ texel by texel."""
    rows = bytearray()
    for y in range(height):
        rows.append(0)
        for x in range(width):
            rows += bytes((rgb[0], (rgb[1] + x) & 255, (rgb[2] + y) & 255))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(bytes(rows), 1)) + chunk(b"IEND", b""))


def six_faces(size: int):
    colours = [(200, 10, 10), (10, 200, 10), (10, 10, 200), (200, 200, 10), (10, 200, 200), (200, 10, 200)]
    return [ec.EnvironmentImage(ec.ImageFormat.PNG, size, size, png(size, size, c)) for c in colours]


def v2(sock: str) -> hostile.Conn:
    c = hostile.Conn(sock, 120)
    c.hello("state-test", max_version=2)
    return c


def call_ok(conn: hostile.Conn, frame, timeout: float = 120.0) -> hostile.Msg:
    m = conn.call(frame, timeout)
    if m.is_error:
        raise hostile.DaemonError(m)
    return m


def atlas_png(conn: hostile.Conn) -> bytes:
    """The atlas image alone (the reply's fixed fields carry the environment generation, which a new
    daemon counts anew)."""
    body = call_ok(conn, lambda rid: ec.encode_get_atlas(rid, ec.ImageFormat.PNG)).body
    at = body.find(b"\x89PNG\r\n\x1a\n")
    assert at >= 0
    return body[at:].rstrip(b"\x00")


def restored_line(daemon: hostile.Daemon) -> str:
    """The daemon's log line saying what it restored and how long each part took."""
    with open(daemon.log_path, errors="replace") as f:
        m = re.search(r"state: restored.*", f.read())
    assert m, daemon.log_tail()
    return m.group(0)


def wait_for_write(state_dir: str, at_least: int, timeout: float = 30.0) -> int:
    """Waits until the writer has written a file of at least `at_least` bytes (the uploads it must hold)."""
    path = os.path.join(state_dir, "scene.state")
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if os.path.exists(path) and os.stat(path).st_size >= at_least:
            return os.stat(path).st_size
        time.sleep(0.05)
    raise AssertionError("the state was not written")


def start(binary: str, state_dir: str, budget: str = "1G") -> hostile.Daemon:
    d = hostile.Daemon(binary, {"--state-dir": state_dir, "--memory-budget": budget})
    try:
        d.start(timeout=120)
    except hostile.StartError as e:
        d.close()
        if e.no_gl:
            pytest.skip(f"envmapd has no GL here: {e}")
        raise
    return d


def test_the_scene_survives_sigkill(binary):
    with tempfile.TemporaryDirectory(prefix="envmapd-state-") as state_dir:
        d = start(binary, state_dir)
        try:
            default_atlas = atlas_png(v2(d.sock))
            c = v2(d.sock)
            body = call_ok(c, hostile.small_mesh_frame).body
            index, generation = struct.unpack_from("<II", body, 0)
            call_ok(c, hostile.select_mesh(index, generation))
            # Kept meshes come back under their ids (keep_mesh is root's by default: persistent_mesh_uids).
            kept = os.geteuid() == 0
            if kept:
                call_ok(c, lambda rid: ec.encode_keep_mesh(rid, index, generation))
            faces = six_faces(64)
            call_ok(c, lambda rid: ec.encode_upload_environment(rid, ec.EnvironmentLayout.SIX_FACES, faces, 0.0))
            before = atlas_png(c)
            assert before != default_atlas
            size = wait_for_write(state_dir, sum(len(f.data) for f in faces))
            d.proc.kill()  # SIGKILL: no chance to write anything more
            d.proc.wait()
        finally:
            d.close()
        d = start(binary, state_dir)
        try:
            c = v2(d.sock)
            assert atlas_png(c) == before, "the environment as uploaded is served again: " + d.log_tail()
            if kept:
                call_ok(c, hostile.select_mesh(index, generation))  # the kept id names its mesh again
            print(f"\n[ figures ] state file {size} bytes (tetrahedron mesh, six 64x64 PNG faces); "
                  + restored_line(d))
        finally:
            d.close()


def test_sighup_returns_to_the_configured_scene_and_the_state_says_so(binary):
    with tempfile.TemporaryDirectory(prefix="envmapd-state-") as state_dir:
        d = start(binary, state_dir)
        try:
            default_atlas = atlas_png(v2(d.sock))
            c = v2(d.sock)
            faces = six_faces(32)
            call_ok(c, lambda rid: ec.encode_upload_environment(rid, ec.EnvironmentLayout.SIX_FACES, faces, 0.0))
            uploaded = wait_for_write(state_dir, sum(len(f.data) for f in faces))
            d.proc.send_signal(signal.SIGHUP)  # [scene] applies again: the saved environment goes
            path = os.path.join(state_dir, "scene.state")
            deadline = time.monotonic() + 30
            while os.stat(path).st_size >= uploaded and time.monotonic() < deadline:
                time.sleep(0.05)
            assert os.stat(path).st_size < uploaded, "SIGHUP's return to the configuration was not saved"
            assert atlas_png(c) == default_atlas
            d.proc.kill()
            d.proc.wait()
        finally:
            d.close()
        d = start(binary, state_dir)
        try:
            assert atlas_png(v2(d.sock)) == default_atlas, "after SIGHUP a restart shows the configured scene"
        finally:
            d.close()


def test_a_corrupt_state_file_is_moved_aside(binary):
    with tempfile.TemporaryDirectory(prefix="envmapd-state-") as state_dir:
        with open(os.path.join(state_dir, "scene.state"), "wb") as f:
            f.write(b"EMSTATE\x00" + os.urandom(200))
        d = start(binary, state_dir)
        try:
            hostile.connect(d.sock, "after-corrupt", 10).close()  # it serves
            assert os.path.exists(os.path.join(state_dir, "scene.state.rejected"))
            assert "rejected" in d.log_tail()
        finally:
            d.close()


@pytest.mark.skipif(os.environ.get("ENVMAPD_STATE_FIGURES") != "1", reason="figures run: ENVMAPD_STATE_FIGURES=1")
def test_figures_a_64_mib_mesh_and_a_2048_environment(binary):
    with tempfile.TemporaryDirectory(prefix="envmapd-state-") as state_dir:
        d = start(binary, state_dir, "3G")
        try:
            c = v2(d.sock)
            mesh = hostile.mesh_of_size(64 << 20)
            m = hostile.upload_mesh(c, mesh, timeout=600)
            assert m is not None and not m.is_error
            index, generation = struct.unpack_from("<II", m.body, 0)
            call_ok(c, hostile.select_mesh(index, generation), 600)
            faces = six_faces(2048)
            call_ok(c, lambda rid: ec.encode_upload_environment(rid, ec.EnvironmentLayout.SIX_FACES, faces, 0.0), 600)
            size = wait_for_write(state_dir, mesh.copies * hostile.TILE_BYTES + sum(len(f.data) for f in faces), 600)
            d.proc.kill()
            d.proc.wait()
        finally:
            d.close()
        d = start(binary, state_dir, "3G")
        try:
            print(f"\n[ figures ] 64 MiB mesh + 2048x2048 six-face environment: state file {size} bytes; "
                  + restored_line(d))
        finally:
            d.close()
