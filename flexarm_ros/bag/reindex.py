"""``flexarm bag reindex BAG``: make the bag of a recorder that died readable again.

What ``ros2 bag reindex`` does, for the two storages the recorder writes.  A recorder
killed with SIGKILL leaves no ``metadata.yaml``; its MCAP file has no summary (nor footer)
and may end inside a chunk, its sqlite3 file holds every committed row.  The messages that
can be read are written anew into a complete bag (metadata v9, MCAP with summary and
index, or sqlite3) in the same directory; the files that were there are kept beside it as
``<name>.unindexed``.

What is lost after a SIGKILL is bounded by the writer: rosbags' MCAP writer closes a chunk
at 1 MiB of uncompressed records, so at most the chunk being filled (1 MiB of messages,
about 1.5 s of the 500 Hz graph's topics) and what the file buffer held; sqlite3 loses
nothing committed.  SIGINT and SIGTERM close the bag and lose nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
import sqlite3
import struct
from typing import Any, BinaryIO, Iterator

from flexarm_core.errors import ConfigError

MAGIC = b'\x89MCAP0\r\n'


@dataclass
class Recovered:
    """What a damaged bag gave back."""

    schemas: dict[int, str] = field(default_factory=dict)            # id -> msgtype
    channels: dict[int, tuple[str, int]] = field(default_factory=dict)  # id -> (topic, schema)
    messages: list[tuple[int, int, bytes]] = field(default_factory=list)  # (channel, t, data)
    truncated: bool = False


def _string(b: BinaryIO) -> str:
    (n,) = struct.unpack('<I', b.read(4))
    return b.read(n).decode()


def _records(b: BinaryIO) -> Iterator[tuple[int, bytes]]:
    """(opcode, body) of each complete record; stops at the first truncated one."""
    while True:
        head = b.read(9)
        if len(head) < 9:
            return
        op, n = head[0], struct.unpack('<Q', head[1:])[0]
        body = b.read(n)
        if len(body) < n:
            raise EOFError
        yield op, body


def _decompress(data: bytes, compression: str) -> bytes:
    if compression == '':
        return data
    if compression == 'zstd':
        try:
            from compression import zstd          # type: ignore[import-not-found]
        except ImportError:
            from backports import zstd            # type: ignore[import-not-found,no-redef]
        return zstd.decompress(data)
    if compression == 'lz4':
        import lz4.frame                          # type: ignore[import-not-found]
        return lz4.frame.decompress(data)
    raise ConfigError(f'unsupported MCAP chunk compression {compression!r}')


def _scan(stream: BinaryIO, out: Recovered) -> None:
    try:
        for op, body in _records(stream):
            b = BytesIO(body)
            if op == 0x03:                                    # Schema
                (sid,) = struct.unpack('<H', b.read(2))
                out.schemas[sid] = _string(b)
            elif op == 0x04:                                  # Channel
                cid, sid = struct.unpack('<HH', b.read(4))
                out.channels[cid] = (_string(b), sid)
            elif op == 0x05:                                  # Message
                cid, _seq, log_time, _pub = struct.unpack('<HIQQ', b.read(22))
                out.messages.append((cid, log_time, b.read()))
            elif op == 0x06:                                  # Chunk
                _start, _end, size, _crc = struct.unpack('<QQQI', b.read(28))
                compression = _string(b)
                (n,) = struct.unpack('<Q', b.read(8))
                raw = _decompress(b.read(n), compression)
                if len(raw) != size:
                    out.truncated = True
                    return
                _scan(BytesIO(raw), out)
            elif op == 0x0F:                                  # DataEnd: summary follows
                return
    except (EOFError, struct.error):
        out.truncated = True


def read_mcap(path: Path) -> Recovered:
    """Every complete record of an MCAP file, summary or not."""
    out = Recovered()
    with open(path, 'rb') as fh:
        if fh.read(8) != MAGIC:
            raise ConfigError(f'{path}: not an MCAP file (magic)')
        _scan(fh, out)
    return out


def read_sqlite(path: Path) -> Recovered:
    """Every committed row of a rosbag2 sqlite3 file."""
    out = Recovered()
    try:
        con = sqlite3.connect(f'file:{path}?mode=ro', uri=True)
        topics = con.execute('SELECT id, name, type FROM topics').fetchall()
        rows = con.execute('SELECT topic_id, timestamp, data FROM messages ORDER BY id')
        types = sorted({t for _i, _n, t in topics})
        out.schemas = dict(enumerate(types, 1))
        sid = {t: i for i, t in out.schemas.items()}
        out.channels = {i: (name, sid[t]) for i, name, t in topics}
        out.messages = [(c, int(t), bytes(d)) for c, t, d in rows]
        con.close()
    except sqlite3.DatabaseError as exc:
        raise ConfigError(f'{path}: cannot read the sqlite3 bag: {exc}') from exc
    return out


def reindex(bag: str | Path) -> dict[str, Any]:
    """Rebuild ``bag`` (a directory) into a complete rosbag2 bag; a report of what was done.

    Raises :class:`ConfigError` naming the file when there is nothing to recover from.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores
    bag = Path(bag)
    files = sorted(p for p in bag.glob('*') if p.suffix in ('.mcap', '.db3'))
    if not bag.is_dir() or not files:
        raise ConfigError(f'{bag}: no .mcap or .db3 file to reindex')
    storage = 'mcap' if files[0].suffix == '.mcap' else 'sqlite3'
    got = Recovered()
    for f in files:
        part = read_mcap(f) if storage == 'mcap' else read_sqlite(f)
        got.schemas.update(part.schemas)
        got.channels.update(part.channels)
        got.messages.extend(part.messages)
        got.truncated |= part.truncated
    meta = bag / 'metadata.yaml'
    for f in [*files, *([meta] if meta.exists() else [])]:
        f.rename(f.with_name(f.name + '.unindexed'))
    typestore = get_typestore(Stores.ROS2_JAZZY)
    tmp = bag / '.reindexed'
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    writer = Writer(tmp, version=9, storage_plugin=plugin)
    writer.open()
    conns = {}
    for cid, (topic, sid) in sorted(got.channels.items()):
        conns[cid] = writer.add_connection(topic, got.schemas[sid], typestore=typestore)
    counts: dict[str, int] = {topic: 0 for topic, _sid in got.channels.values()}
    for cid, t, data in sorted(got.messages, key=lambda m: m[1]):
        if cid in conns:
            writer.write(conns[cid], t, data)
            topic = got.channels[cid][0]
            counts[topic] = counts.get(topic, 0) + 1
    writer.close()
    for f in tmp.iterdir():
        name = f.name.replace('.reindexed', bag.name) if f.name != 'metadata.yaml' \
            else f.name
        f.rename(bag / name)
    tmp.rmdir()
    # metadata.yaml names the storage file: keep them agreed
    meta.write_text(meta.read_text().replace('.reindexed.', f'{bag.name}.'))
    return {'bag': str(bag), 'storage': storage, 'messages': sum(counts.values()),
            'topics': counts, 'truncated': got.truncated,
            'kept': [f.name + '.unindexed' for f in files]}
