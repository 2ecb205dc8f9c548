"""envmapd against hostile clients (ctest label `hostile`): every attack is made of legal requests (or
legal-looking framing), from root, while a good client under uid 65534 pings every 10 ms.

Each attack is measured by hostile.measure(): the good client's ping latency (no ping may wait
> 1 s), the daemon's RSS (peak <= memory budget + start-up RSS + 96 MiB; after <= start-up RSS + 64
MiB) and fd count (back to what it was before the attack), plus the attack's own checks ("_fail").
The figures are printed as one table per test at the end of the run.

The daemon is started with --memory-budget 256M --hello-timeout-ms 1000 and the contract's other
defaults (hostile.DEFAULTS); flags a binary does not list in --help are dropped, and
test_contract_flags_listed_in_help fails for them.
"""

import os
import socket
import time

import pytest

import hostile as h
from conftest import daemon_env, missing
from hostile import MiB, ec


def check(record, result):
    record(result)
    problems = result.problems + result.notes.get("_fail", [])
    assert not problems, "\n".join([h.markdown_table(h.TABLE_HEAD, [result.row()])] + problems)


def attack(env, record, name, fn, **kw):
    check(record, h.measure(env.daemon, env.good, name, fn, **kw))


def fill_to_limit(d, conns, count, name, fails, already=0):
    """A limit on connections (max-connections-per-peer, max-clients) as the tests of those limits
    check it: `count` connections, appended to `conns` (the caller closes them), each completes its
    hello; the next one gets one busy error for no request (request id 0) and is closed. `already`:
    the connections the limit counts that are open before (the good client). What goes wrong goes into
    `fails`; returns the extra connection's first frame (None if it got none)."""
    for i in range(count):
        try:
            conns.append(h.connect(d.sock, f"{name}{i}", 10))
        except (h.DaemonError, h.Closed, OSError) as e:
            fails.append(f"connection {already + i + 1} of {already + count} refused: {e}")
            break
    extra = h.Conn(d.sock, 10)
    frames, how, _ = extra.read_until_close(3.0)
    extra.close()
    if how == "timeout" or not frames or frames[0].code != h.code("busy") or frames[0].request_id != 0:
        fails.append(f"connection {already + count + 1}: {[f.describe() for f in frames]} then {how} "
                     f"(expected one busy error, request id 0, then close)")
    return frames[0] if frames else None


@pytest.fixture(scope="class")
def env(request, binary):
    """One daemon (and its good client) for all the tests of a class, started with the class's
    DAEMON_FLAGS and named DAEMON_NAME: each class below is one set of limits, and this is the one
    place that starts a daemon for it (TestShutdown overrides it with a daemon per test)."""
    with daemon_env(binary, request.cls.DAEMON_FLAGS, request.cls.DAEMON_NAME) as e:
        yield e


def test_contract_flags_listed_in_help(binary):
    """Every flag of the contract is in envmapd --help (the other tests drop flags that are not)."""
    known = h.supported_flags(binary)
    missing = [f for f in h.CONTRACT_FLAGS if f not in known]
    assert not missing, f"envmapd --help lists none of {missing}"


# ---- one daemon with the contract's defaults (budget 256M, hello timeout 1 s) ------------------------------


class TestDefaultLimits:
    DAEMON_FLAGS, DAEMON_NAME = {}, "default-limits"

    def test_good_client_runs_under_another_uid(self, env):
        """The good client is its own peer (per-uid limits protect it from the root attacker). CI runs as
        root, so there (ENVMAP_CI=1) not being root fails."""
        if os.geteuid() != 0:
            missing("not root: the good client runs under our own uid")
        assert env.good.uid == h.GOOD_UID
        assert env.good.alive()
        assert env.good.window(0, time.monotonic())["n"] > 0

    def test_raytrace_4096(self, env, record):
        """One 4096² raytrace (raw, inline: a 64 MiB reply): a frame or a budget error; pings stay fast."""
        attack(env, record, "raytrace 4096²", lambda: h.attack_raytrace(env.daemon, 4096))

    def test_disconnect_cancels_raytrace(self, env, record):
        """A 4096² raytrace whose client disconnects stops using CPU. Measured as the daemon's CPU rate
        while it traces against its rate after the close (after a 150 ms grace), not as seconds: the
        machine is shared, so the trace's own rate is the yardstick (at least 0.1 CPU s in 1 s, and
        the rate after the close under a tenth of it)."""
        d = env.daemon

        def run():
            c = h.connect(d.sock, "cancel-by-close")
            c.send(h.render_frame(4096, 4096, mode=5)(c.rid()))
            busy = _cpu_over(d.pid, 1.0)
            c.close()
            t_close = time.monotonic()
            time.sleep(0.15)
            idle = _cpu_over(d.pid, 1.0)
            fails = []
            if busy < 0.1:
                fails.append(f"the raytrace did not seem to run ({busy:.2f} CPU s in 1 s)")
            elif idle > 0.1 * busy:
                fails.append(f"{idle:.2f} CPU s used in the second after the close, against {busy:.2f} while "
                             f"tracing: not cancelled")
            return {"cpu_busy_s": f"{busy:.2f}/1.0", "cpu_after_close_s": f"{idle:.2f}/1.0",
                    "t": f"{time.monotonic() - t_close:.2f}", "_fail": fails}

        attack(env, record, "raytrace, then close", run)

    def test_superseding_render_cancels_raytrace(self, env, record):
        """A newer render on the same connection ends a running 4096² raytrace: its one answer is
        superseded (a frame would mean it ran to the end), and the newer one is served. The waits are
        generous (30 s, 60 s): the outcome, not the speed, is checked."""
        d = env.daemon

        def run():
            fails = []
            with h.connect(d.sock, "supersede", 30) as c:
                rt = c.rid()
                c.send(h.render_frame(4096, 4096, mode=5)(rt))
                _cpu_over(d.pid, 0.5)
                small = c.rid()
                t0 = time.monotonic()
                c.send(h.render_frame(64, 64, mode=1)(small))
                try:
                    first = c.wait(rt, 30.0)
                    rt_s = time.monotonic() - t0
                    if not first.is_error or first.code != h.code("superseded"):
                        fails.append(f"the raytrace's answer: {first.describe()} (expected superseded)")
                except TimeoutError:
                    first, rt_s = None, None
                    fails.append("the running raytrace was not answered within 30 s of a newer render")
                try:
                    second = c.wait(small, 60.0)
                    small_s = time.monotonic() - t0
                    if second.msg_type != h.T_FRAME:
                        fails.append(f"the newer render: {second.describe()}")
                except TimeoutError:
                    second, small_s = None, None
                    fails.append("the newer render was not served within 60 s")
            return {"raytrace": h._outcome(first), "raytrace_s": _f(rt_s), "newer": h._outcome(second),
                    "newer_s": _f(small_s), "_fail": fails}

        attack(env, record, "raytrace, superseded", run)

    def test_upload_mesh_192mib(self, env, record):
        """A 192 MiB upload_mesh: mesh_uploaded (then released) or busy/limit_exceeded; RSS bounded."""
        attack(env, record, "upload_mesh 192 MiB", lambda: h.attack_big_upload(env.daemon, 192 * MiB))

    def test_upload_mesh_maximum_size(self, env, record):
        """Two uploads of the protocol's largest mesh (8 Mi vertices, 50 M indices: 384 MiB, more than
        the 256 MiB budget) from one connection: refused, RSS bounded, the connection usable."""
        def run():
            notes = {}
            fails = []
            mesh = h.MeshUpload(128)
            with h.connect(env.daemon.sock, "max-mesh", 60) as c:
                for i in range(2):
                    m = h.upload_mesh(c, mesh, timeout=60)
                    notes[f"upload{i}"] = h._outcome(m)
                    if m.msg_type == h.T_MESH_UPLOADED:
                        fails.append(f"a {mesh.body_length / MiB:.0f} MiB mesh was accepted under a "
                                     f"{env.daemon.budget / MiB:.0f} MiB budget")
                        c.call(lambda rid: ec.encode_release_mesh(rid, *h.mesh_id(m)))
                    elif m.is_error and m.code not in h.v1_budget_codes():
                        fails.append(f"upload: {m.describe()}")
                c.ping(1)
            notes["MiB"] = f"{mesh.body_length / MiB:.0f}"
            notes["_fail"] = fails
            return notes

        attack(env, record, "upload_mesh 384 MiB ×2", run)

    def test_upload_over_budget_v2(self, env, record):
        """v2: a request that does not fit the budget gets over_budget (45), not busy; the connection stays."""
        def run():
            fails = []
            with h.Conn(env.daemon.sock, 60) as c:
                c.hello("over-budget-v2", max_version=2)
                assert c.version == 2, f"asked for versions 1..2, the daemon chose {c.version}"
                m = h.upload_mesh(c, h.MeshUpload(128), timeout=60)
                if not m.is_error or m.code != h.code("over_budget"):
                    fails.append(f"a 384 MiB upload under a 256 MiB budget on v2: {m.describe()} (expected over_budget)")
                c.expect(lambda rid: ec.encode_ping(rid, 1), h.T_PONG)
            return {"answer": h._outcome(m), "_fail": fails}

        attack(env, record, "upload 384 MiB, v2", run)

    def test_no_hello_sockets(self, env, record):
        """64 sockets that connect and never hello: each gets one error (request id 0: hello_required
        after the 1 s hello timeout, or busy past the per-peer limit) and is closed."""
        attack(env, record, "64 sockets, no hello", lambda: h.attack_no_hello(env.daemon, 64))

    def test_connection_flood_500(self, env, record):
        """500 connections at once: at most max-connections-per-peer admitted, every other one gets a busy
        error frame (not a bare close); a client of another uid still gets in; the good client keeps
        working."""
        attack(env, record, "500 connections", lambda: h.attack_flood(env.daemon, 500))

    def test_per_peer_connection_limit(self, env, record):
        """max-connections-per-peer (16) connections of one uid hello fine; the next gets busy (request id
        0) and is closed; once one closes a new one gets in."""
        d = env.daemon

        def run():
            limit = d.int_setting("--max-connections-per-peer")
            fails = []
            conns = []
            try:
                refused = fill_to_limit(d, conns, limit, "peer-", fails)
                if conns:
                    conns.pop().close()
                    time.sleep(0.2)
                    try:
                        h.connect(d.sock, "after-one-closed", 10).close()
                    except (h.DaemonError, h.Closed, OSError) as e:
                        fails.append(f"no connection admitted after one of {limit} closed: {e}")
            finally:
                for c in conns:
                    c.close()
            return {"limit": limit, "extra": h._outcome(refused), "_fail": fails}

        attack(env, record, "per-peer connections", run)

    def test_memfd_renders_never_read(self, env, record):
        """2048² raw memfd renders requested and never read: at most max-memfd-frames memfds exist
        (Shmem delta <= 4 × 16 MiB + 32 MiB), the other renders wait; once read, all are answered."""
        attack(env, record, "memfd 2048², never read", lambda: h.attack_memfd_never_read(env.daemon, 2048, 12))

    def test_memfd_frames_wait_for_release_v2(self, env, record):
        """v2: memfd frames count until release_frame, not until read: a client that reads its frames
        but never releases them gets exactly max-memfd-frames of them (one render at a time, each
        waited for); the next render waits however long the client reads; one release_frame lets it
        through, as a frame."""
        d = env.daemon
        limit = d.int_setting("--max-memfd-frames")

        def run():
            fails = []
            frames = []   # read, fds kept open, never released
            waited = None
            with h.Conn(d.sock, 30) as c:
                # Version 2 exactly: its render layout is version 1's (hostile.render_frame's).
                c.hello("memfd-v2", max_version=2)
                assert c.version == 2, f"asked for versions 1..2, the daemon chose {c.version}"
                for i in range(limit):
                    m = c.call(h.render_frame(512, 512, delivery=1, eye=(0.6 + 0.001 * i, 1.2, 3.2)), 60)
                    if m.msg_type != h.T_FRAME:
                        fails.append(f"memfd render {i + 1} of max-memfd-frames {limit}: {m.describe()}")
                        m.close_fd()
                        break
                    frames.append(m)
                held = len(frames)
                if held == limit:
                    rid = c.rid()
                    c.send(h.render_frame(512, 512, delivery=1, eye=(0.7, 1.2, 3.2))(rid))
                    try:  # must not come: it waits for a release (a late frame here fails below)
                        early = c.read_msg(2.0)
                        early.close_fd()
                        fails.append(f"render {limit + 1} answered with {limit} frames unreleased: {early.describe()}")
                    except TimeoutError:
                        seq = ec.decode_frame(frames[0].body, frames[0].flags, version=2).sequence
                        frames.pop(0).close_fd()
                        c.send(ec.encode_release_frame(c.rid(), seq))
                        # The release's ack and the waiting render's frame, in either order.
                        for _ in range(2):
                            try:
                                m = c.read_msg(60)
                            except TimeoutError:
                                fails.append("nothing within 60 s of a release_frame")
                                break
                            if m.request_id == rid:
                                waited = m
                                break
                            if m.msg_type != h.T_ACK:
                                fails.append(f"release_frame: {m.describe()} (expected ack)")
                        if waited is None:
                            fails.append(f"render {limit + 1} not answered after one release_frame")
                        elif waited.msg_type != h.T_FRAME:
                            fails.append(f"render {limit + 1} after one release_frame: {waited.describe()}")
                        if waited is not None:
                            waited.close_fd()
                for m in frames:
                    m.close_fd()
            return {"held": held, "limit": limit, "after_release": h._outcome(waited), "_fail": fails}

        attack(env, record, "memfd v2, never released", run)

    @pytest.mark.parametrize("kind", ["ping", "unknown"])
    def test_announced_512mib_body(self, env, record, kind):
        """A header announcing a 512 MiB body for a ping (limit_exceeded) or an unknown type
        (unknown_message_type): the error comes right after the header, before any body byte; the body is
        read and discarded (RSS does not grow); the connection stays usable."""
        t, expect = (h.T_PING, h.code("limit_exceeded")) if kind == "ping" else (h.T_UNKNOWN,
                                                                                h.code("unknown_message_type"))
        attack(env, record, f"512 MiB body, {kind}", lambda: h.attack_announced_body(env.daemon, t, expect))

    def test_png_faces_decode_to_4096(self, env, record):
        """Six small PNGs (~65 KiB each) whose IHDR says 4096² (384 MiB decoded): ack or a budget error."""
        attack(env, record, "6 PNG faces → 4096²", lambda: h.attack_png_faces(env.daemon, 4096))

    def test_slowloris(self, env, record):
        """Eight connections send a hello one byte every 100 ms: hello_required and closed after the
        hello timeout; a ninth, after its hello, sends a ping the same way and gets its pong."""
        attack(env, record, "slowloris", lambda: h.attack_slowloris(env.daemon, 8, 0.1))

    def test_png_renders_never_read(self, env, record):
        """2048² PNG inline renders requested and never read (the reply bytes pile up): RSS bounded;
        the renders wait or the client is disconnected after the stall timeout."""
        attack(env, record, "PNG 2048², never read", lambda: h.attack_png_never_read(env.daemon, 2048, 6))

    def test_raw_inline_renders_never_read(self, env, record):
        """2048² raw inline renders (16 MiB replies) requested and never read: the unsent output is
        bounded (RSS), the renders wait or the client is disconnected after the stall timeout."""
        attack(env, record, "raw 2048² inline, never read", lambda: h.attack_raw_never_read(env.daemon, 2048, 16))

    def test_get_uvs_flood(self, env, record):
        """1000 get_uvs pipelined from different eyes: each answered (uv_buffer or busy), pings fast."""
        attack(env, record, "get_uvs ×1000", lambda: h.attack_uvs_flood(env.daemon, 1000, 512))

    def test_disconnect_mid_upload(self, env, record):
        """Four 64 MiB uploads cut off half way by a close; then a whole one succeeds (memory and budget
        of the cut ones given back), meshes_live unchanged."""
        attack(env, record, "upload cut mid-body ×4", lambda: h.attack_disconnect_mid_upload(env.daemon, 64 * MiB, 4))

    def test_still_serving_after_everything(self, env):
        """After every attack above: the daemon lives, a render and stats work, no mesh is left, and its
        RSS is within 64 MiB of the start-up RSS (nothing accumulated over the attacks)."""
        d = env.daemon
        assert d.alive(), d.log_tail()
        with h.connect(d.sock, "final") as c:
            m = c.call(h.render_frame(64, 48), 30)
            assert m.msg_type == h.T_FRAME, m.describe()
            st = c.stats()
        h.wait_quiet(d.pid)
        rss = d.snapshot().rss
        problems = []
        if st["meshes_live"]:
            problems.append(f"{st['meshes_live']} meshes alive with none of their connections open")
        if rss > d.startup.rss + h.AFTER_MARGIN:
            problems.append(f"RSS {rss / MiB:.0f} MiB after all attacks > start-up {d.startup.rss / MiB:.0f} + "
                            f"{h.AFTER_MARGIN / MiB:.0f} MiB")
        assert not problems, problems


# ---- a large mesh rendered: a daemon of its own ----------------------------------------------------------------


class TestLargeMesh:
    """On a daemon of its own, so that what the scene of a large mesh leaves behind is measured here
    and not charged to the other attacks (TestDefaultLimits' last test checks their sum)."""
    DAEMON_FLAGS, DAEMON_NAME = {}, "large-mesh"

    def test_large_mesh_render_and_get_uvs(self, env, record):
        """A 12 MiB mesh (0.5 M triangles: as large as the budget lets a scene be rendered) uploaded,
        selected, one atlas-proj render and one get_uvs: each succeeds (a frame, a uv_buffer; timed_out
        accepted); RSS bounded, pings fast."""
        attack(env, record, "12 MiB mesh: render + get_uvs", lambda: h.attack_mesh_render_uvs(env.daemon, 12 * MiB))


# ---- meshes: small maximum mesh size, ownership ------------------------------------------------------------


# Room for max-meshes-per-peer (8) of the largest meshes (12 MiB each) in max-mesh-bytes-per-peer, so
# the count limit, not the bytes one, is what the uploads meet.
MESH_FLAGS = {"--max-mesh-vertices": str(4 * h.TILE_VERTICES), "--max-mesh-indices": str(4 * h.TILE_INDICES + 3),
              "--max-mesh-bytes-per-peer": str(128 * MiB)}


class TestMeshOwnership:
    DAEMON_FLAGS, DAEMON_NAME = MESH_FLAGS, "meshes"

    def test_many_maximum_size_meshes(self, env, record):
        """20 uploads of the largest mesh the limits allow (12 MiB) from one connection: exactly
        max-meshes-per-peer (8) live, the rest limit_exceeded/busy; another uid can still upload; all of
        them are released when the connection closes."""
        attack(env, record, "20 max-size meshes", lambda: h.attack_many_meshes(env.daemon, 20))

    def test_release_mesh_of_another_connection(self, env, record):
        """release_mesh of a mesh another connection uploaded: unknown_mesh_id on v1 (not_owner on v2);
        the owner can still select and release it."""
        d = env.daemon

        def run():
            fails = []
            with h.connect(d.sock, "owner") as a, h.connect(d.sock, "thief") as b:
                index, gen = h.mesh_id(a.expect(h.small_mesh_frame, h.T_MESH_UPLOADED))
                m = b.call(lambda rid: ec.encode_release_mesh(rid, index, gen))
                if not m.is_error or m.code != h.code("unknown_mesh_id"):
                    fails.append(f"another connection's release_mesh: {m.describe()} (expected unknown_mesh_id)")
                b.ping(1)
                s = a.call(h.select_mesh(index, gen))
                if s.msg_type != h.T_ACK:
                    fails.append(f"the owner's select_scene after the attempt: {s.describe()}")
                a.call(h.select_default_sphere)
                r = a.call(lambda rid: ec.encode_release_mesh(rid, index, gen))
                if r.msg_type != h.T_ACK:
                    fails.append(f"the owner's release_mesh: {r.describe()}")
            return {"other_release": h._outcome(m), "owner_select": h._outcome(s), "owner_release": h._outcome(r),
                    "_fail": fails}

        attack(env, record, "release another's mesh", run)

    def test_release_mesh_of_another_connection_v2(self, env):
        """The same on a v2 connection: not_owner (46)."""
        d = env.daemon
        with h.Conn(d.sock) as a, h.Conn(d.sock) as b:
            a.hello("owner-v2", max_version=2)
            b.hello("thief-v2", max_version=2)
            assert (a.version, b.version) == (2, 2), f"asked for versions 1..2, the daemon chose {a.version}, {b.version}"
            up = a.call(h.small_mesh_frame)
            assert up.msg_type == h.T_MESH_UPLOADED, up.describe()
            index, gen = h.mesh_id(up)
            m = b.call(lambda rid: ec.encode_release_mesh(rid, index, gen))
            assert m.is_error and m.code == h.code("not_owner"), m.describe()

    def test_mesh_released_when_owner_closes(self, env):
        """A connection's meshes go when it closes: the id names nothing afterwards."""
        d = env.daemon
        with h.connect(d.sock, "owner") as a:
            index, gen = h.mesh_id(a.expect(h.small_mesh_frame, h.T_MESH_UPLOADED))
        time.sleep(0.2)
        with h.connect(d.sock, "later") as b:
            assert b.stats()["meshes_live"] == 0
            m = b.call(h.select_mesh(index, gen))
            assert m.is_error and m.code in (h.code("unknown_mesh_id"), h.code("stale_mesh_id")), m.describe()


# ---- a 4100-byte frame limit, an idle timeout, eight clients -------------------------------------------------


SMALL_FLAGS = {"--max-frame-bytes": "4100", "--idle-timeout-ms": "1500", "--max-clients": "8"}


class TestSmallLimits:
    DAEMON_FLAGS, DAEMON_NAME = SMALL_FLAGS, "small-limits"

    def test_raw_inline_reply_over_max_frame_bytes(self, env, record):
        """--max-frame-bytes 4100: a 998×1 raw inline render fits (24 + 80 + 3992 = 4096) and is served;
        999×1 (24 + 80 + pad8(3996) = 4104) is refused with limit_exceeded up front; the connection stays."""
        d = env.daemon

        def run():
            fails = []
            with h.connect(d.sock, "frame-limit") as c:
                ok = c.call(h.render_frame(998, 1), 30)
                if ok.msg_type != h.T_FRAME:
                    fails.append(f"998×1 raw inline: {ok.describe()} (expected a frame of 4096 bytes)")
                t0 = time.monotonic()
                bad = c.call(h.render_frame(999, 1), 30)
                if not bad.is_error or bad.code != h.code("limit_exceeded"):
                    fails.append(f"999×1 raw inline: {bad.describe()} (expected limit_exceeded)")
                refused_ms = (time.monotonic() - t0) * 1000
                try:
                    c.ping(3, 5)
                except (h.Closed, TimeoutError, h.DaemonError) as e:
                    fails.append(f"connection unusable after the refusal: {e}")
            return {"998x1": h._outcome(ok), "999x1": h._outcome(bad), "refused_ms": f"{refused_ms:.0f}", "_fail": fails}

        attack(env, record, "999×1 raw, 4100-byte frames", run)

    def test_replies_larger_than_max_frame_bytes(self, env, record):
        """Other replies that cannot fit 4100 bytes (a get_uvs buffer, a 512² PNG, a 320×240 memfd frame):
        an error frame each, never a silent disconnect."""
        d = env.daemon

        def run():
            fails = []
            out = {}
            with h.connect(d.sock, "big-replies") as c:
                for name, f in (("get_uvs", h.get_uvs_frame()), ("png512", h.render_frame(512, 512, fmt=1)),
                                ("memfd", h.render_frame(320, 240, delivery=1))):
                    try:
                        m = c.call(f, 30)
                        m.close_fd()
                        out[name] = h._outcome(m)
                        if not m.is_error and len(m.body) + 24 > 4100:
                            fails.append(f"{name}: a {len(m.body) + 24}-byte reply under max-frame-bytes 4100")
                    except (h.Closed, TimeoutError) as e:
                        out[name] = f"lost: {e}"
                        fails.append(f"{name}: {e} (a client is never disconnected without an error frame)")
                        break
            out["_fail"] = fails
            return out

        attack(env, record, "replies over 4100 bytes", run)

    def test_max_clients(self, env, record):
        """--max-clients 8 (the good client is one): seven more connections hello; the next one gets busy
        (request id 0) and is closed."""
        d = env.daemon

        def run():
            fails = []
            conns = []
            try:
                ninth = fill_to_limit(d, conns, 7, "c", fails, already=1)
            finally:
                for c in conns:
                    c.close()
            return {"admitted": len(conns) + 1, "ninth": h._outcome(ninth), "_fail": fails}

        attack(env, record, "max-clients 8", run)

    def test_idle_timeout(self, env, record):
        """--idle-timeout-ms 1500: a connection that says nothing after its hello gets an error (request id
        0) and is closed within idle timeout + 1 s; the good client (pinging) stays."""
        d = env.daemon

        def run():
            fails = []
            c = h.connect(d.sock, "idle")
            t0 = time.monotonic()
            frames, how, when = c.read_until_close(d.ms("--idle-timeout-ms") + 3.0)
            c.close()
            waited = when - t0
            if how == "timeout":
                fails.append(f"an idle connection still open after {waited:.1f} s")
            elif not frames or not frames[-1].is_error or frames[-1].request_id != 0:
                fails.append(f"closed ({how}) after {waited:.1f} s without an error frame: {[f.describe() for f in frames]}")
            elif waited > d.ms("--idle-timeout-ms") + 1.0:
                fails.append(f"closed only after {waited:.1f} s")
            return {"closed_after_s": f"{waited:.1f}", "error": h._outcome(frames[-1] if frames else None),
                    "_fail": fails}

        attack(env, record, "idle 1.5 s", run)


# ---- SIGTERM -------------------------------------------------------------------------------------------------


class TestShutdown:
    @pytest.fixture
    def env(self, binary):
        with daemon_env(binary, {"--shutdown-timeout-ms": "2000"}, "shutdown", good=False) as e:
            yield e

    def _sigterm_while(self, env, start):
        d = env.daemon
        c, rid = start(d)
        t0 = time.monotonic()
        rc, secs = d.terminate(15)
        frames, how, _ = c.read_until_close(3.0)
        c.close()
        limit = d.ms("--shutdown-timeout-ms")
        problems = []
        if rc != 0:
            problems.append(f"exit status {rc} (expected 0); log: {d.log_tail(500)}")
        if secs > limit + 0.5:
            problems.append(f"exited {secs:.2f} s after SIGTERM (shutdown timeout {limit:.1f} s)")
        if not frames:
            problems.append(f"the busy client saw the connection end ({how}) without an error frame")
        elif rid is not None and not any(f.request_id == rid and f.is_error and f.code == h.code("shutting_down")
                                         for f in frames):
            problems.append(f"request {rid} not answered shutting_down: {[f.describe() for f in frames]}")
        return rc, secs, frames, problems, time.monotonic() - t0

    def test_sigterm_during_raytrace_4096(self, env):
        """SIGTERM while a 4096² raytrace runs: exit 0 well within the shutdown timeout (the job is
        cancelled), and the client gets an answer (shutting_down) before the close."""
        def start(d):
            c = h.connect(d.sock, "raytrace")
            rid = c.rid()
            c.send(h.render_frame(4096, 4096, mode=5)(rid))
            _cpu_over(d.pid, 0.5)
            return c, rid

        rc, secs, frames, problems, _ = self._sigterm_while(env, start)
        print(f"SIGTERM during a 4096² raytrace: exit {rc} after {secs:.2f} s; answers: "
              f"{[f.describe() for f in frames]}")
        assert not problems, problems

    def test_sigterm_during_upload(self, env):
        """SIGTERM while a 192 MiB upload is half sent: exit 0 within the shutdown timeout."""
        def start(d):
            c = h.connect(d.sock, "upload")
            mesh = h.mesh_of_size(192 * MiB)
            h.upload_mesh(c, mesh, stop_after=mesh.body_length // 2)
            return c, None   # mid-frame: no request to answer

        rc, secs, frames, problems, _ = self._sigterm_while(env, start)
        problems = [p for p in problems if "without an error frame" not in p]  # mid-frame: nothing to answer
        print(f"SIGTERM during an upload: exit {rc} after {secs:.2f} s")
        assert not problems, problems


# ---- helpers ---------------------------------------------------------------------------------------------------


def _cpu_over(pid, seconds):
    c0 = h.cpu_seconds(pid)
    time.sleep(seconds)
    return h.cpu_seconds(pid) - c0


def _f(v):
    return "-" if v is None else f"{v:.2f}"
