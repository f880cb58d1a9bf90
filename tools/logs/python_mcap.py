#!/usr/bin/env python3
"""A robosoc log read by the MCAP project's own Python reader (indexed and streaming) with its
protobuf decoder, from the schema stored in the file: every frame decodes, in order, and the
summary counts them. Usage: python3 tools/logs/python_mcap.py LOG.mcap"""
import sys

from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory


def main(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        frames, last = 0, -1
        for _, channel, _, msg in reader.iter_decoded_messages():
            if channel.topic == "/robosoc/frame":
                assert msg.frame_number > last, f"frame {msg.frame_number} after {last}"
                last = msg.frame_number
                frames += 1
    with open(path, "rb") as f:
        records = StreamReader(f, emit_chunks=True, validate_crcs=True).records
        chunks = sum(1 for r in records if type(r).__name__ == "Chunk")
    assert summary.statistics.message_count == frames + 1, (summary.statistics.message_count, frames)
    assert chunks == frames + 1, (chunks, frames)
    print(f"python mcap: {path}: {frames} frames decoded from the file's own schema, "
          f"{chunks} chunks with valid CRCs, {len(summary.attachment_indexes)} positions attachment(s)")


if __name__ == "__main__":
    main(sys.argv[1])
