"""Encoding and decoding against SPEC.md's worked examples, the C++ encoder, and hostile replies."""

import dataclasses
import os
import pathlib
import struct
import subprocess

import pytest

import envmapd_client as ec


def test_hello_matches_spec_example(examples):
    # The example's client speaks only version 1; by default this module offers 1..2.
    assert ec.encode_hello(1, "envmapctl", 1, 1) == examples["hello"]
    assert struct.unpack("<2I", ec.encode_hello(1, "envmapctl")[24:32]) == (1, 4)


def test_render_matches_spec_example(examples):
    r = ec.Render(eye=(0, 0, 3), target=(0, 0, 0), up=(0, 1, 0), vertical_fov_deg=45.0, width=2, height=1,
                  mode=ec.RenderMode.ATLAS_PROJ)
    assert ec.encode_render(2, r) == examples["render"]
    r.quality = ec.RenderQuality.refined(0.25, texture_filter=ec.TextureFilter.TRILINEAR)
    assert ec.encode_render(6, r) == examples["render_v3"]


def test_get_uvs_and_upload_mesh_match_spec_examples(examples):
    # SPEC.md §9.7's bytes, written by hand: checked here and by the C++ codec (spec_example_test).
    g = ec.GetUvs(eye=(0, 0, 3), cull_backfaces=True, uv_kind=ec.UvKind.PROJECTIVE,
                  atlas_layout=ec.AtlasLayout.GRID_3X2, face_size=64, gutter=2)
    assert ec.encode_get_uvs(7, g) == examples["get_uvs"]
    assert ec.encode_upload_mesh(8, [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 0, 1)] * 3, [0, 1, 2]) == examples["upload_mesh"]


def test_hello_reply_example_decodes(examples):
    frame = examples["hello_reply"]
    header = ec.decode_header(frame[:24])
    assert header.msg_type == ec.MessageType.HELLO_REPLY and header.request_id == 1
    reply = ec.decode_hello_reply(frame[24:])
    assert reply.version == 1
    assert reply.active_backend == ec.Backend.EGL_SURFACELESS
    assert reply.modes == [0, 1, 2, 3, 4, 5]
    assert reply.formats == [0, 1] and reply.deliveries == [0, 1] and reply.backends == [2, 3]
    assert reply.limits == ec.Limits()
    assert reply.server_description == "envmapd 0.1.0"


def test_hello_reply_v2_example_decodes(examples):
    frame = examples["hello_reply_v2"]
    reply = ec.decode_hello_reply(frame[24:])
    assert reply.version == 2
    assert reply.active_backend == ec.Backend.EGL_SURFACELESS
    assert reply.requested_backend == ec.BackendRequest.EGL_GBM
    assert reply.backend_fallback_reason == "egl-gbm: no DRM render node under /dev/dri (not on this machine)"
    assert reply.modes == [1] and reply.backends == [2, 3] and reply.server_description == "envmapd 0.2.0"


def test_hello_reply_v1_has_no_fallback_fields(examples):
    reply = ec.decode_hello_reply(examples["hello_reply"][24:])
    assert reply.requested_backend == ec.BackendRequest.AUTO and reply.backend_fallback_reason == ""


def test_hello_reply_v2_hostile_fields(examples):
    body = bytearray(examples["hello_reply_v2"][24:])
    bad = bytearray(body)
    struct.pack_into("<I", bad, 64, 6)  # no such requested_backend
    with pytest.raises(ec.ProtocolError, match="requested_backend"):
        ec.decode_hello_reply(bytes(bad))
    bad = bytearray(body)
    struct.pack_into("<I", bad, 68, 5000)  # past max_string_bytes
    with pytest.raises(ec.ProtocolError, match="backend_fallback_reason_length"):
        ec.decode_hello_reply(bytes(bad))
    with pytest.raises(ec.ProtocolError, match="truncated"):
        ec.decode_hello_reply(bytes(body[:-8]))


def test_resources_example(examples):
    assert ec.encode_get_resources(3) == examples["get_resources"]
    frame = examples["resources"]
    header = ec.decode_header(frame[:24])
    assert header.msg_type == ec.MessageType.RESOURCES and header.request_id == 3 and header.body_length == 128
    r = ec.decode_resources(frame[24:])
    assert (r.memory_budget, r.memory_used, r.memory_peak) == (1 << 30, 12 << 20, 16 << 20)
    assert (r.over_budget_refusals, r.jobs_cancelled, r.clients_connected, r.max_clients) == (2, 1, 3, 64)
    assert (r.memfd_frames_in_flight, r.max_memfd_frames, r.hello_timeout_ms, r.idle_timeout_ms) == (1, 4, 5000, 0)
    assert ec.RESOURCES_FIELDS[0] == "memory_budget" and ec.RESOURCES_FIELDS[-1] == "idle_timeout_ms"


def test_resources_body_is_exactly_128_bytes():
    body = struct.pack("<11Q10I", *range(1, 22))
    assert ec.decode_resources(body).idle_timeout_ms == 21
    with pytest.raises(ec.ProtocolError, match="truncated"):
        ec.decode_resources(body[:120])
    with pytest.raises(ec.ProtocolError, match="trailing"):
        ec.decode_resources(body + bytes(8))


def test_version_2_codes_and_types():
    assert (ec.ErrorCode.OVER_BUDGET, ec.ErrorCode.NOT_OWNER, ec.ErrorCode.TIMED_OUT) == (45, 46, 47)
    assert ec.DaemonError(46, 0x000C, "x", 1).code_name == "not_owner"
    assert (ec.MessageType.RELEASE_FRAME, ec.MessageType.GET_RESOURCES, ec.MessageType.KEEP_MESH) == (0xA, 0xB, 0xC)
    assert ec.MessageType.RESOURCES == 0x800B
    assert (ec.MIN_PROTOCOL_VERSION, ec.MAX_PROTOCOL_VERSION) == (1, 4)


def test_frame_example_decodes(examples):
    frame = examples["frame"]
    header = ec.decode_header(frame[:24])
    f = ec.decode_frame(frame[24:], header.flags)
    assert (f.width, f.height, f.mode, f.sequence, f.queue_ns, f.render_ns) == (2, 1, 1, 1, 1500, 350000)
    assert f.data == bytes([255, 0, 0, 255, 0, 128, 255, 255])


def test_frame_v2_example_carries_the_generation(examples):
    frame = examples["frame_v2"]
    header = ec.decode_header(frame[:24])
    f = ec.decode_frame(frame[24:], header.flags, version=2)
    assert f.environment_generation == 7 and f.data == bytes([255, 0, 0, 255, 0, 128, 255, 255])
    with pytest.raises(ec.ProtocolError):
        ec.decode_frame(frame[24:], header.flags, version=1)  # 8 bytes too many for version 1
    assert ec.decode_frame(examples["frame"][24:], 0, version=1).environment_generation is None


def test_atlas_event_and_subscribe_examples(examples):
    assert ec.encode_subscribe(4, (1 << ec.EventKind.ENVIRONMENT_CHANGED) | (1 << ec.EventKind.SCENE_CHANGED)) == examples["subscribe"]
    assert ec.encode_get_atlas(5, ec.ImageFormat.RAW_RGBA8, ec.Delivery.INLINE) == examples["get_atlas"]
    event = examples["event"]
    header = ec.decode_header(event[:24])
    assert header.msg_type == ec.MessageType.EVENT and header.request_id == 0
    assert ec.decode_event(event[24:]) == ec.Event(ec.EventKind.ENVIRONMENT_CHANGED, 1, 7)
    atlas = examples["atlas"]
    header = ec.decode_header(atlas[:24])
    a = ec.decode_atlas(atlas[24:], header.flags)
    assert (a.width, a.height, a.atlas_layout, a.face_size, a.gutter) == (18, 3, ec.AtlasLayout.STRIP_6X1, 1, 1)
    assert (a.delivery, a.byte_length, a.environment_generation, a.sequence) == (ec.Delivery.MEMFD, 1234, 7, (1 << 63) + 1)
    with pytest.raises(ec.ProtocolError, match="FD_ATTACHED"):
        ec.decode_atlas(atlas[24:], 0)
    body = bytearray(atlas[24:])
    body[0] = 19  # width disagrees with the layout
    with pytest.raises(ec.ProtocolError, match="size"):
        ec.decode_atlas(bytes(body), header.flags)


def test_atlas_levels():
    assert [ec.atlas_level_count(n, g) for n, g in [(64, 2), (128, 4), (64, 3), (6, 2), (64, 64), (1, 1)]] == [2, 3, 1, 2, 7, 1]
    with pytest.raises(ValueError, match="level 7"):
        ec.encode_get_atlas(1, ec.ImageFormat.PNG, ec.Delivery.INLINE, 7)
    # Level 1 of a 3x2 atlas of 8-texel faces and gutter 2: 4-texel faces, gutter 1, 18 x 12.
    def body(width, height, level):
        fixed = struct.pack("<8I4Q", width, height, ec.AtlasLayout.GRID_3X2, 8, 2, ec.ImageFormat.RAW_RGBA8,
                            ec.Delivery.INLINE, level, width * height * 4, 1, 0, 0)
        return fixed + bytes(width * height * 4)
    a = ec.decode_atlas(body(18, 12, 1), 0)
    assert (a.width, a.height, a.level, a.face_size, a.gutter) == (18, 12, 1, 8, 2)
    with pytest.raises(ec.ProtocolError, match="size"):
        ec.decode_atlas(body(36, 24, 1), 0)  # level 0's size with level 1
    with pytest.raises(ec.ProtocolError, match="level 2"):
        ec.decode_atlas(body(9, 6, 2), 0)  # a gutter of half a texel


# The same messages as tests/client/protocol_dump.cpp encodes with the C++ library.
def python_messages():
    return {
        "hello": ec.encode_hello(7, "python"),
        "render": ec.encode_render(8, ec.Render(eye=(0.5, 1.25, 3.0), width=64, height=48, mode=ec.RenderMode.ATLAS,
                                                box_projection=True, image_format=ec.ImageFormat.PNG,
                                                delivery=ec.Delivery.MEMFD)),
        "get_uvs": ec.encode_get_uvs(9, ec.GetUvs(eye=(0.6, 1.2, 3.2), cull_backfaces=False,
                                                  object_transform=ec.translation(0.25, -0.5, 1.0),
                                                  uv_kind=ec.UvKind.PROJECTIVE, atlas_layout=ec.AtlasLayout.CROSS,
                                                  face_size=64, gutter=3)),
        "render_v3": ec.encode_render(22, ec.Render(width=32, height=16, mode=ec.RenderMode.RAYTRACE,
                                                    quality=ec.RenderQuality.refined(
                                                        0.25, flags=ec.QUALITY_EXACT_POSE,
                                                        texture_filter=ec.TextureFilter.BILINEAR, reference_samples=4))),
        "get_uvs_v3": ec.encode_get_uvs(23, ec.GetUvs(face_size=128, quality=ec.UvQuality(
            flags=ec.QUALITY_DIRECTION_ERROR_SET, max_direction_error=0.5))),
        "select_scene": ec.encode_select_scene(10, ec.ObjectKind.TORUS, [1.5, 0.5, 24, 12], ec.RoomKind.BUILTIN_ROOM,
                                               5.0, ec.translation(0, 0.5, 0)),
        "upload_mesh": ec.encode_upload_mesh(11, [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 0, 1)] * 3, [0, 1, 2]),
        "upload_environment": ec.encode_upload_environment(
            12, ec.EnvironmentLayout.STRIP_6X1, [ec.EnvironmentImage(ec.ImageFormat.RAW_RGBA8, 6, 1, bytes(range(24)))]),
        "upload_environment_v2": ec.encode_upload_environment(
            21, ec.EnvironmentLayout.STRIP_6X1, [ec.EnvironmentImage(ec.ImageFormat.RADIANCE_HDR, 6, 1, b"#?RADIANCE\n")],
            exposure_stops=-1.5),
        "get_stats": ec.encode_get_stats(13),
        "ping": ec.encode_ping(14, 0x0123456789ABCDEF),
        "release_mesh": ec.encode_release_mesh(15, 2, 3),
        "release_frame": ec.encode_release_frame(16, 0x0102030405060708),
        "get_resources": ec.encode_get_resources(17),
        "keep_mesh": ec.encode_keep_mesh(18, 4, 5),
        "get_atlas": ec.encode_get_atlas(19, ec.ImageFormat.RAW_RGBA8, ec.Delivery.MEMFD),
        "get_atlas_level": ec.encode_get_atlas(21, ec.ImageFormat.PNG, ec.Delivery.INLINE, 2),
        "subscribe": ec.encode_subscribe(20, ec.ALL_EVENTS),
    }


def cxx_messages():
    tool = os.environ.get("ENVMAP_PROTOCOL_DUMP")
    if not tool:
        pytest.skip("ENVMAP_PROTOCOL_DUMP is not set (ctest sets it)")
    out = subprocess.run([tool], check=True, capture_output=True, text=True).stdout
    return {name: bytes.fromhex(hexed) for name, hexed in (line.split() for line in out.splitlines())}


def test_message_types_match_the_cxx_table():
    # protocol/message_table.h is the one list of message types; the Python client's MessageType and
    # its version-2 set must hold every row of it, and nothing else.
    tool = os.environ.get("ENVMAP_PROTOCOL_DUMP")
    if not tool:
        pytest.skip("ENVMAP_PROTOCOL_DUMP is not set (ctest sets it)")
    out = subprocess.run([tool, "--message-table"], check=True, capture_output=True, text=True).stdout
    rows = [line.split() for line in out.splitlines()]
    assert len(rows) >= 25
    table = {name.upper(): int(value) for name, value, _ in rows}
    assert table == {m.name: m.value for m in ec.MessageType}
    since = {name.upper(): int(version) for name, _, version in rows}
    assert since == {m.name: v for m, v in ec.FIRST_VERSION.items()}


def test_wire_schema_is_the_cxx_codecs():
    # The fixed fields every encoder and decoder of this package reads come from _wire_schema.json, which
    # envmap_protocol_dump --wire-schema prints from the C++ codec's schema: the committed file must be
    # exactly that output (regenerate it with the command in its "$comment").
    tool = os.environ.get("ENVMAP_PROTOCOL_DUMP")
    if not tool:
        pytest.skip("ENVMAP_PROTOCOL_DUMP is not set (ctest sets it)")
    out = subprocess.run([tool, "--wire-schema"], check=True, capture_output=True, encoding="utf-8").stdout
    committed = pathlib.Path(ec.__file__).with_name("_wire_schema.json").read_text(encoding="utf-8")
    assert committed == out, "client/python/envmapd_client/_wire_schema.json is stale: regenerate it"


def test_wire_schema_lays_fields_end_to_end():
    # Each field starts where the previous one ended, and each version's layout is a prefix of the next.
    sizes = {"u32": 4, "reserved": 4, "u64": 8, "f32": 4, "bool": 4, "enum": 4, "vec2": 8, "vec3": 12, "mat4": 64}
    for message, fields in ec._WIRE_FIELDS.items():
        offset, since = 0, 0
        for name, kind, at, field_since in fields:
            assert at == offset, (message, name)
            assert field_since >= since, (message, name)
            offset, since = offset + sizes[kind], field_since
    assert len(ec._pack_fields("render", dataclasses.asdict(ec.Render()) | {"format": 0}, 1)) == 64


def test_requests_match_the_cxx_encoder():
    cxx = cxx_messages()
    py = python_messages()
    assert sorted(cxx) == sorted(py)
    for name in py:
        assert py[name] == cxx[name], name


def error_body(code, failed_type, message):
    raw = message.encode()
    return struct.pack("<4I", code, failed_type, len(raw), 0) + raw + b"\0" * (-len(raw) % 8)


def test_error_body_decodes_verbatim():
    assert ec.decode_error(error_body(21, 5, "render: width 0 — bad")) == (21, 5, "render: width 0 — bad")


@pytest.mark.parametrize("bad", [
    b"EMAQ" + bytes(20),                                        # wrong magic
    struct.pack("<4sHHIIQ", b"EMAP", 2, 0x8008, 0, 8, 1),       # framing version 2
    struct.pack("<4sHHIIQ", b"EMAP", 1, 0x8008, 0, 9, 1),       # misaligned body length
    struct.pack("<4sHHIIQ", b"EMAP", 1, 0x8008, 0, 1 << 30, 1), # over max_frame_bytes
    struct.pack("<4sHHIIQ", b"EMAP", 1, 0x8008, 2, 8, 1),       # reserved flag
])
def test_bad_headers_are_refused(bad):
    with pytest.raises(ec.ProtocolError):
        ec.decode_header(bad)


def uv_fixed(nv, ni, faces=None):
    faces = faces or [(0, ni)] + [(ni, 0)] * 5
    body = struct.pack("<8I", nv, ni, 2, 0, 4, 1, 18, 12)
    body += b"".join(struct.pack("<2I", *f) for f in faces) + struct.pack("<6Q", 1, 0, 0, 0, ni // 3, 0)
    return body


def test_uv_buffer_counts_are_checked_before_use():
    with pytest.raises(ec.ProtocolError, match="exceeds the limit"):
        ec.decode_uv_buffer(uv_fixed(0xFFFFFFFF, 3))
    with pytest.raises(ec.ProtocolError, match="truncated"):
        ec.decode_uv_buffer(uv_fixed(1000, 3))  # announces 48000 bytes that are not there
    vertex = struct.pack("<3f3f2f3fI", *([0.0] * 11), 0)
    ok = uv_fixed(3, 3) + vertex * 3 + struct.pack("<3I", 0, 1, 2) + bytes(4)
    assert len(ec.decode_uv_buffer(ok).vertices) == 3
    with pytest.raises(ec.ProtocolError, match="names no vertex"):
        ec.decode_uv_buffer(uv_fixed(3, 3) + vertex * 3 + struct.pack("<3I", 0, 1, 3) + bytes(4))
    with pytest.raises(ec.ProtocolError, match="trailing"):
        ec.decode_uv_buffer(ok + bytes(8))


def test_error_message_length_is_checked():
    with pytest.raises(ec.ProtocolError):
        ec.decode_error(struct.pack("<4I", 21, 5, 1 << 20, 0))


def test_png_size():
    ihdr = b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + b"IHDR" + struct.pack(">II", 33, 17) + bytes(5)
    assert ec.png_size(ihdr) == (33, 17)
    with pytest.raises(ValueError):
        ec.png_size(b"GIF89a" + bytes(30))
