#!/usr/bin/env python3
"""A robosoc log read by the MCAP project's own Python reader (indexed and streaming) with its
protobuf decoder, from the schemas stored in the file, and its Foxglove channels decoded again
with Foxglove's published schema definitions (foxglove-schemas-protobuf): every frame decodes in
order, the summary counts every message, the scene draws the field, the robots and the ball, and
the transforms move them. Usage: python3 tools/logs/python_mcap.py LOG.mcap"""
import sys
from collections import Counter

from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

SDK = {
    "/foxglove/transforms": FrameTransforms,
    "/foxglove/scene": SceneUpdate,
    "/foxglove/referee": Log,
}


def main(path):
    counts = Counter()
    frames, last = 0, -1
    entities, children, first_pos, moved, events = set(), set(), {}, set(), 0
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        for schema, channel, message, msg in reader.iter_decoded_messages():
            counts[channel.topic] += 1
            if channel.topic == "/robosoc/frame":
                assert msg.frame_number > last, f"frame {msg.frame_number} after {last}"
                last = msg.frame_number
                frames += 1
            elif channel.topic in SDK:
                cls = SDK[channel.topic]
                assert schema.name == cls.DESCRIPTOR.full_name, (schema.name, channel.topic)
                # The same bytes through Foxglove's own generated classes.
                sdk = cls.FromString(message.data)
                assert sdk.SerializeToString(deterministic=True) == msg.SerializeToString(
                    deterministic=True
                ), channel.topic
                if channel.topic == "/foxglove/scene":
                    entities.update(e.id for e in sdk.entities)
                    assert any(e.id == "field" and e.lines for e in sdk.entities)
                elif channel.topic == "/foxglove/transforms":
                    for t in sdk.transforms:
                        assert t.parent_frame_id == "field", t.parent_frame_id
                        children.add(t.child_frame_id)
                        p = (round(t.translation.x, 3), round(t.translation.y, 3))
                        if first_pos.setdefault(t.child_frame_id, p) != p:
                            moved.add(t.child_frame_id)
                else:
                    assert sdk.message and sdk.name.startswith("referee/"), sdk
                    events += 1
    with open(path, "rb") as f:
        records = StreamReader(f, emit_chunks=True, validate_crcs=True).records
        chunks = sum(1 for r in records if type(r).__name__ == "Chunk")
    stats = summary.statistics
    assert stats.message_count == sum(counts.values()), (stats.message_count, counts)
    by_topic = {summary.channels[c].topic: n for c, n in stats.channel_message_counts.items()}
    assert by_topic == dict(counts), (by_topic, counts)
    assert chunks == frames + 1, (chunks, frames)
    assert len(summary.chunk_indexes) == chunks, (len(summary.chunk_indexes), chunks)
    assert counts["/foxglove/transforms"] == frames, counts
    assert "ball" in entities and "ball" in children, (entities, children)
    robots = {c for c in children if c != "ball"}
    assert robots and robots <= entities, (robots, entities)
    assert moved, "nothing moved"
    print(
        f"python mcap: {path}: {frames} frames decoded from the file's own schema, {chunks} "
        f"chunks with valid CRCs and {len(summary.chunk_indexes)} chunk indexes, "
        f"{len(summary.attachment_indexes)} positions attachment(s); Foxglove (SDK schemas): "
        f"{counts['/foxglove/scene']} scenes of {len(entities)} entities, {len(robots)} robots "
        f"and the ball in the transforms ({len(moved)} moved), {events} referee log messages"
    )


if __name__ == "__main__":
    main(sys.argv[1])
