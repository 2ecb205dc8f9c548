"""The Python client against a real envmapd (started by the `daemon` fixture; skipped without it)."""

import pytest

import envmapd_client as ec


@pytest.fixture
def client(daemon):
    with ec.Client.connect_unix(daemon, timeout=20) as c:
        yield c


def test_hello_negotiates_the_newest_common_version(daemon, client):
    # This module and the daemon of this tree speak the same newest version: that one is chosen.
    reply = client.hello("pytest")
    assert reply.version == ec.MAX_PROTOCOL_VERSION
    # An older client's newest is the daemon's choice, down to version 1.
    for newest in range(ec.MIN_PROTOCOL_VERSION, ec.MAX_PROTOCOL_VERSION):
        with ec.Client.connect_unix(daemon, timeout=20, min_version=1, max_version=newest) as older:
            assert older.hello("pytest-older").version == newest
    assert ec.RenderMode.ATLAS_PROJ in reply.modes
    assert ec.Delivery.MEMFD in reply.deliveries
    assert reply.server_description.startswith("envmapd")


def test_request_before_hello_gets_hello_required(client):
    with pytest.raises(ec.DaemonError) as err:
        client.ping(1)
    assert err.value.code == ec.ErrorCode.HELLO_REQUIRED
    client.hello()
    assert client.ping(42) == 42


def test_raw_and_memfd_frames_agree(client):
    client.hello()
    request = ec.Render(eye=(0.6, 1.2, 3.2), width=64, height=48)
    raw = client.render(request)
    assert raw.delivery == ec.Delivery.INLINE and len(raw.data) == 64 * 48 * 4
    request.delivery = ec.Delivery.MEMFD
    mapped = client.render(request)
    assert mapped.delivery == ec.Delivery.MEMFD
    assert bytes(mapped.data) == raw.data
    request.image_format, request.delivery = ec.ImageFormat.PNG, ec.Delivery.INLINE
    png = client.render(request)
    assert png.data[:8] == b"\x89PNG\r\n\x1a\n" and ec.png_size(png.data) == (64, 48)


def _frame_or_superseded(client, request_id):
    """The frame of a render sent ahead, or None where the daemon dropped it for the newer one sent
    while it was still pending (superseded, SPEC.md §5.6): the newest render is never dropped."""
    try:
        return client.take_frame(request_id)
    except ec.DaemonError as e:
        assert e.code == ec.ErrorCode.SUPERSEDED, e
        return None


def test_renders_sent_ahead_are_taken_by_their_ids(client):
    client.hello()
    poses = [ec.Render(eye=(0.2 * i - 0.3, 1.2, 3.2), width=64, height=48, delivery=ec.Delivery.MEMFD)
             for i in range(3)]

    def pixels(frame):
        data = bytes(frame.data)
        frame.data.close()
        if client.version >= 2:
            client.release_frame(frame.sequence)
        return data

    blocking = [pixels(client.render(r)) for r in poses]
    # Keeping one ahead, as a client drawing frames does: send the next, then take the last.
    ahead = client.send_render(poses[0])
    for i in (1, 2):
        sent = client.send_render(poses[i])
        frame = _frame_or_superseded(client, ahead)
        if frame is not None:
            assert pixels(frame) == blocking[i - 1]
        ahead = sent
    # A ping between sending and taking: the frame that arrives meanwhile is kept for take_frame.
    assert client.ping(7) == 7
    assert pixels(client.take_frame(ahead)) == blocking[2]
    with pytest.raises(ec.UsageError):
        client.take_frame(ahead)  # each frame is taken once
    # At most MAX_RENDERS_AHEAD outstanding: the next is refused here, nothing sent; they may be
    # taken newest first (the older answers are kept meanwhile).
    ids = [client.send_render(poses[0]) for _ in range(ec.MAX_RENDERS_AHEAD)]
    with pytest.raises(ec.UsageError):
        client.send_render(poses[0])
    frames = [_frame_or_superseded(client, i) for i in reversed(ids)]
    assert frames[0] is not None, "the newest render is never superseded"
    for frame in frames:
        if frame is not None:
            assert pixels(frame) == blocking[0]
    assert client.ping(8) == 8


def test_invalid_render_error_passes_through(client):
    client.hello()
    with pytest.raises(ec.DaemonError) as err:
        client.render(ec.Render(width=0))
    assert err.value.code == ec.ErrorCode.INVALID_FIELD
    assert err.value.failed_type == ec.MessageType.RENDER
    assert "width" in err.value.message
    assert client.ping(5) == 5  # still usable


def test_uv_buffer_and_stats(client):
    client.hello()
    uvs = client.get_uvs(ec.GetUvs(eye=(0.6, 1.2, 3.2), cull_backfaces=False, face_size=64, gutter=2))
    assert uvs.triangles_out == len(uvs.indices) // 3 > 0
    assert (uvs.atlas_width, uvs.atlas_height) == (3 * 68, 2 * 68)
    for f, (first, count) in enumerate(uvs.faces):
        assert all(uvs.vertices[uvs.indices[i]].face == f for i in range(first, first + count))
    stats = client.stats()
    assert stats["uv_buffers_generated"] >= 1 and stats["clients_connected"] >= 1
    # Version 3's list: the thirteen named counters first, then the daemon's own (SPEC.md §5.10).
    assert list(stats)[:13] == list(ec.STATS_FIELDS)
    assert "environment_full_uploads" in stats and "environment_face_uploads" in stats
    # A bound of the request's own against refinement off (the daemon's preset refines by default).
    def with_bound(bound: float) -> ec.UvBuffer:
        return client.get_uvs(ec.GetUvs(eye=(0.6, 1.2, 3.2), cull_backfaces=False, face_size=64, gutter=2,
                                        quality=ec.UvQuality(ec.QUALITY_DIRECTION_ERROR_SET, bound)))
    assert len(with_bound(0.1).vertices) > len(with_bound(0.0).vertices)
    # Version 4: the fast preset is the unrefined buffer at infinity, whatever the daemon's preset.
    fast = client.get_uvs(ec.GetUvs(eye=(0.6, 1.2, 3.2), cull_backfaces=False, face_size=64, gutter=2,
                                    preset=ec.UvPreset(preset=ec.QualityPreset.FAST)))
    infinite = client.get_uvs(ec.GetUvs(eye=(0.6, 1.2, 3.2), cull_backfaces=False, face_size=64, gutter=2,
                                        quality=ec.UvQuality(ec.QUALITY_DIRECTION_ERROR_SET, 0.0),
                                        preset=ec.UvPreset(projection=ec.Projection.INFINITE)))
    assert fast.vertices == infinite.vertices and fast.indices == infinite.indices


def test_a_version_1_client_is_still_served(daemon):
    with ec.Client.connect_unix(daemon, timeout=20, min_version=1, max_version=1) as c:
        assert c.hello("pytest-v1").version == 1
        with pytest.raises(ec.VersionError):
            c.resources()  # refused here, not sent
        frame = c.render(ec.Render(eye=(0.6, 1.2, 3.2), width=32, height=24, delivery=ec.Delivery.MEMFD))
        assert len(frame.data) == 32 * 24 * 4
        frame.data.close()
        assert c.ping(3) == 3


def test_version_2_resources_and_release_frame(client):
    reply = client.hello()
    if reply.version < 2:
        with pytest.raises(ec.VersionError):
            client.resources()
        return
    r = client.resources()
    assert r.max_memfd_frames >= 1 and r.clients_connected >= 1
    request = ec.Render(eye=(0.6, 1.2, 3.2), width=32, height=24, delivery=ec.Delivery.MEMFD)
    for _ in range(2 * r.max_memfd_frames):  # more frames than may be in flight: each is released
        frame = client.render(request)
        frame.data.close()
        client.release_frame(frame.sequence)
    assert client.ping(4) == 4


def test_atlas_inline_and_memfd_agree_and_name_the_uv_options(client):
    assert client.hello().version == 4
    png = client.get_atlas()
    assert png.data[:8] == b"\x89PNG\r\n\x1a\n" and ec.png_size(png.data) == (png.width, png.height)
    assert (png.atlas_layout, png.face_size, png.gutter) == (ec.AtlasLayout.GRID_3X2, 64, 2)
    raw = client.get_atlas(ec.ImageFormat.RAW_RGBA8, ec.Delivery.INLINE)
    mapped = client.get_atlas(ec.ImageFormat.RAW_RGBA8, ec.Delivery.MEMFD)
    assert mapped.sequence >= 1 << 63 and bytes(mapped.data) == raw.data
    mapped.data.close()
    client.release_frame(mapped.sequence)
    uvs = client.get_uvs(ec.GetUvs(atlas_layout=raw.atlas_layout, face_size=raw.face_size, gutter=raw.gutter))
    assert (uvs.atlas_width, uvs.atlas_height) == (raw.width, raw.height)
    assert uvs.environment_generation == raw.environment_generation


def test_atlas_levels_halve_the_image_and_stop_where_the_gutter_does(client):
    client.hello()
    base = client.get_atlas(ec.ImageFormat.RAW_RGBA8)
    one = client.get_atlas(ec.ImageFormat.RAW_RGBA8, ec.Delivery.INLINE, level=1)
    assert (one.level, one.face_size, one.gutter) == (1, base.face_size, base.gutter)
    assert (one.width * 2, one.height * 2) == (base.width, base.height)
    assert len(one.data) == one.width * one.height * 4
    with pytest.raises(ec.DaemonError, match="mip levels 0..1") as refused:
        client.get_atlas(ec.ImageFormat.PNG, ec.Delivery.INLINE, level=2)  # gutter 2 / 4: no texel
    assert refused.value.code == ec.ErrorCode.LIMIT_EXCEEDED
    assert client.ping(5) == 5  # the connection stays usable


def test_events_follow_an_upload_by_another_client(daemon, client):
    client.hello()
    client.subscribe(1 << ec.EventKind.ENVIRONMENT_CHANGED)
    before = client.get_atlas(ec.ImageFormat.RAW_RGBA8).environment_generation
    with ec.Client.connect_unix(daemon, timeout=20) as other:
        other.hello()
        face = bytes([10, 200, 30, 255]) * (64 * 64)
        other.upload_environment(ec.EnvironmentLayout.SIX_FACES,
                                 [ec.EnvironmentImage(ec.ImageFormat.RAW_RGBA8, 64, 64, face)] * 6)
    event = client.wait_event(10.0)
    assert event is not None and event.kind == ec.EventKind.ENVIRONMENT_CHANGED
    assert event.generation > before and event.faces == 0x3F
    atlas = client.get_atlas(ec.ImageFormat.RAW_RGBA8)
    assert atlas.environment_generation == event.generation
    assert atlas.data[:4] == bytes([10, 200, 30, 255])  # every texel, gutters included, is the new face
    assert client.wait_event(0.2) is None  # one upload, one event


def radiance_strip(value: int) -> bytes:
    """A 6x1 Radiance file (flat scanline: under 8 texels wide), every texel RGBE (value, value, value, 129): 2·value/256."""
    return b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 6\n" + bytes([value, value, value, 129]) * 6


def test_hdr_environments_need_version_2_and_are_tone_mapped(daemon, client):
    client.hello()
    strip = [ec.EnvironmentImage(ec.ImageFormat.RADIANCE_HDR, 6, 1, radiance_strip(128))]  # linear 1.0
    client.upload_environment(ec.EnvironmentLayout.STRIP_6X1, strip)
    dark = client.get_atlas(ec.ImageFormat.RAW_RGBA8)
    client.upload_environment(ec.EnvironmentLayout.STRIP_6X1, strip, exposure_stops=3.0)  # 8.0: white
    bright = client.get_atlas(ec.ImageFormat.RAW_RGBA8)
    # The atlas is 8-bit; a linear 1.0 is the fitted ACES curve's 0.80, sRGB code 232, at exposure 0.
    assert bright.environment_generation > dark.environment_generation
    # Every texel of the atlas (faces and gutters, all from the uniform strip): 54 of 54 measured.
    texels = len(dark.data) // 4
    assert texels > 0
    assert bytes(dark.data) == bytes([232, 232, 232, 255]) * texels
    assert bytes(bright.data) == bytes([255, 255, 255, 255]) * texels
    with pytest.raises(ec.DaemonError) as err:
        client.upload_environment(ec.EnvironmentLayout.STRIP_6X1,
                                  [ec.EnvironmentImage(ec.ImageFormat.RADIANCE_HDR, 6, 1, radiance_strip(128)[:-4])])
    assert err.value.code == ec.ErrorCode.IMAGE_DECODE_FAILED
    assert "Radiance HDR: truncated" in str(err.value)
    with ec.Client.connect_unix(daemon, timeout=20, min_version=1, max_version=1) as old:
        old.hello()
        with pytest.raises(ec.VersionError):
            old.upload_environment(ec.EnvironmentLayout.STRIP_6X1, strip)
        assert old.ping(3) == 3
