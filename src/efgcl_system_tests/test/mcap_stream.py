"""What mcap's own streaming reader gets from a recording that is still being written (or was never finished):
the decoded messages up to the last complete record, for tests that wait on what a recorder has put on disk."""

from mcap.exceptions import EndOfFile, McapError, RecordLengthLimitExceeded
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory


def readable_messages(bag):
    """[(topic, decoded message)] of the complete records in ``bag``, in file order."""
    decoder = DecoderFactory()
    schemas, channels, out = {}, {}, []
    with open(bag, "rb") as f:
        try:
            for record in StreamReader(f, validate_crcs=True).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    decode = decoder.decoder_for(record.message_encoding, schemas[record.schema_id])
                    channels[record.id] = (record.topic, decode)
                elif isinstance(record, Message):
                    topic, decode = channels[record.channel_id]
                    out.append((topic, decode(record.data)))
        except (EndOfFile, McapError, RecordLengthLimitExceeded):
            pass  # the stream ends inside the unfinished last chunk (a cut or garbage length)
    return out
