// The one list of the wire's message types (SPEC.md §5): each type's enumerator, wire value, wire
// name, message struct and the protocol version that added it. Everything that enumerates messages
// is expanded from here: the MessageType enum (frame.h), message_type_name and the version a type
// needs (names.cpp), message_type_of<T>() and the Request, Reply and Message variants (messages.h),
// the decoder's dispatch (decode.cpp: each type's parse overload), and the explicit instantiations
// of encode and validate. A new message is one row here, its struct, its field schema
// (src/message_schema.h; a tail or a layout the schema cannot say adds a parse overload and a
// write_tail or write_body) and its validate rule; spec_tables_test checks the rows and the fields
// against SPEC.md's tables.
//
// X(Enumerator, wire value, wire name (an identifier), struct, first version). Requests have bit 15
// of the value clear, replies set; each list is in wire value order.
#pragma once

#define ENVMAP_PROTOCOL_REQUESTS(X)                                      \
  X(Hello, 0x0001, hello, Hello, 1)                                      \
  X(SelectScene, 0x0002, select_scene, SelectScene, 1)                   \
  X(UploadMesh, 0x0003, upload_mesh, UploadMesh, 1)                      \
  X(UploadEnvironment, 0x0004, upload_environment, UploadEnvironment, 1) \
  X(Render, 0x0005, render, Render, 1)                                   \
  X(GetUvs, 0x0006, get_uvs, GetUvs, 1)                                  \
  X(GetStats, 0x0007, get_stats, GetStats, 1)                            \
  X(Ping, 0x0008, ping, Ping, 1)                                         \
  X(ReleaseMesh, 0x0009, release_mesh, ReleaseMesh, 1)                   \
  X(ReleaseFrame, 0x000A, release_frame, ReleaseFrame, 2)                \
  X(GetResources, 0x000B, get_resources, GetResources, 2)                \
  X(KeepMesh, 0x000C, keep_mesh, KeepMesh, 2)                            \
  X(GetAtlas, 0x000D, get_atlas, GetAtlas, 2)                            \
  X(Subscribe, 0x000E, subscribe, Subscribe, 2)

// A reply to request X is 0x8000 | X, except that select_scene, upload_environment, release_mesh,
// release_frame, keep_mesh and subscribe answer with ack, and any request may be answered with
// error. event answers no request: the daemon pushes it (request id 0) to a subscriber.
#define ENVMAP_PROTOCOL_REPLIES(X)                        \
  X(Ack, 0x8000, ack, Ack, 1)                             \
  X(HelloReply, 0x8001, hello_reply, HelloReply, 1)       \
  X(MeshUploaded, 0x8003, mesh_uploaded, MeshUploaded, 1) \
  X(Frame, 0x8005, frame, RenderedFrame, 1)               \
  X(UvBuffer, 0x8006, uv_buffer, UvBufferReply, 1)        \
  X(Stats, 0x8007, stats, StatsReply, 1)                  \
  X(Pong, 0x8008, pong, Pong, 1)                          \
  X(Resources, 0x800B, resources, ResourcesReply, 2)      \
  X(Atlas, 0x800D, atlas, AtlasReply, 2)                  \
  X(Event, 0x8010, event, Event, 2)                       \
  X(Error, 0x80FF, error, ErrorReply, 1)

#define ENVMAP_PROTOCOL_MESSAGES(X) ENVMAP_PROTOCOL_REQUESTS(X) ENVMAP_PROTOCOL_REPLIES(X)
