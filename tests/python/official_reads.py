"""How many messages the official Python `mcap` reader gets from each damaged copy of a
log: the log at argv[1], each copy one byte changed, as JSON lines [offset, byte] on
stdin. Prints one count per line, in order: the most of the seeking reader (which uses
the summary) and the linear one, each counted up to the error that stopped it."""
import io
import json
import sys

from mcap.reader import NonSeekingReader, SeekingReader

base = open(sys.argv[1], "rb").read()


def count(make):
    n = 0
    try:
        for _ in make().iter_messages():
            n += 1
    except Exception:  # noqa: BLE001 - a damaged file stops a reader; what it read counts
        pass
    return n


for line in sys.stdin:
    offset, value = json.loads(line)
    data = bytearray(base)
    data[offset] = value
    blob = bytes(data)
    seeking = count(lambda: SeekingReader(io.BytesIO(blob), validate_crcs=True))
    linear = count(lambda: NonSeekingReader(io.BytesIO(blob), validate_crcs=True))
    print(max(seeking, linear), flush=True)
