"""Bags of IESP runs: rosbag2 directories with MCAP storage, written and read without ROS.

ROS-free (``mcap``, ``rosbags``, numpy; matplotlib for the figures): the recorder and replay nodes
are thin wrappers around this module, and ``iesp-bag`` (``bag_cli.py``) is its command line.

**Format.** A bag is a directory ``<name>/`` holding ``<name>_0.mcap`` and ``metadata.yaml``
(rosbag2 format version 9, storage ``mcap``), as ``ros2 bag record -s mcap`` writes it: profile
``ros2``, CDR messages, one ``ros2msg`` schema per type with the full message definition (its
dependencies appended after ``====`` / ``MSG:`` lines), each channel's offered QoS in its metadata,
the rosbag2 metadata also inside the MCAP (metadata record ``rosbag2``). Foxglove, PlotJuggler,
``ros2 bag info/play`` and the rosbags / mcap readers open it. The scenario file of a run is stored
as MCAP metadata ``iesp_scenario`` (path and YAML text), so the bag alone scores the run.

**Bag time** (MCAP ``log_time``, what ``ros2 bag play`` paces by) is the message's own stamp in
simulated time: ``header.stamp`` for stamped types, ``clock`` for ``/clock`` (the first field of
either is a ``builtin_interfaces/Time``, read straight from the CDR bytes, no deserialisation);
a message without a stamp gets the newest stamp written so far. A lockstep run is paced by the CPU,
not the wall clock, so its wall times mean nothing, while sim time makes the bag's time axis that of
the paper's figures and identical between two runs of the same scenario. ``publish_time`` holds
the wall-clock receive time (ns since the epoch), for latency studies. Consequence: a bag starts at
1970-01-01 00:00:00 (sim time 0) in ``ros2 bag info``; play it with ``--clock`` or use its
``/clock``.

**Chunking and faults.** Messages go into zstd (or lz4) chunks of ``chunk_size`` bytes
(uncompressed, default 128 KiB, about 0.3 s of a 200 Hz run); each chunk is written, flushed and
``fsync``-ed as soon as it is full, and at least every ``flush_period`` seconds of wall time.
After SIGKILL or a power cut the file ends inside (or right after) a chunk and lacks its summary
and ``metadata.yaml``: :func:`open_bag` reads it as *partial* (``partial=True``): every complete
chunk, i.e. all but at most the last ``chunk_size`` bytes or ``flush_period`` seconds of data.
:func:`recover` rewrites such a bag into a complete one.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import struct
import time
from dataclasses import dataclass, field
from pathlib import Path

from iesp_common.config import excerpt, read_yaml, read_yaml_text
from iesp_common.events import events_from
from iesp_common.graph import GRAPH_TOPICS, LATCHED_TOPICS   # every topic of the graph (iesp_common.graph)
from iesp_common.limits import Range
from iesp_common.wheels import WHEEL_NAMES

MCAP_MAGIC = b"\x89MCAP0\r\n"
DEFAULT_CHUNK_SIZE = 128 * 1024
DEFAULT_FLUSH_PERIOD = 1.0
#: an MCAP chunk's size (uncompressed) the writer takes
CHUNK_SIZE = Range(1024, 64 * 2**20, "bytes")
#: the chunk compressions the writer takes
COMPRESSIONS = ("zstd", "lz4", "none")
#: a period or wait of the recorder
NON_NEGATIVE_TIME = Range(0.0, math.inf, "s")
SCENARIO_METADATA = "iesp_scenario"


class BagError(Exception):
    """A bag cannot be written or read; the message names the file and what is wrong."""


# ---------------------------------------------------------------------------------- types

def _msg_dirs():
    dirs = []
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            dirs.append(Path(prefix) / "share" / "iesp_msgs" / "msg")
    dirs.append(Path(__file__).resolve().parents[2] / "iesp_msgs" / "msg")   # src/ layout (unit tests)
    return dirs


_TYPESTORE = None


def typestore():
    """rosbags typestore: ROS 2 Jazzy's standard types plus iesp_msgs (from its .msg files)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore
        ts = get_typestore(Stores.ROS2_JAZZY)
        for d in _msg_dirs():
            files = sorted(d.glob("*.msg"))
            if files:
                types = {}
                for f in files:
                    types.update(get_types_from_msg(f.read_text(), f"iesp_msgs/msg/{f.stem}"))
                ts.register(types)
                break
        else:
            raise BagError("iesp_msgs message definitions not found (looked in "
                           + ", ".join(str(d) for d in _msg_dirs()) + ")")
        _TYPESTORE = ts
    return _TYPESTORE


def _register_schema(ts, name, text):
    """Register the types of an embedded ``ros2msg`` schema (definition + dependencies)."""
    from rosbags.typesys import get_types_from_msg
    sep = "=" * 80 + "\n"
    types, current = {}, name
    for part in text.split(sep):
        if part.startswith("MSG: "):
            first, _, rest = part.partition("\n")
            dep = first[5:].strip()
            if "/msg/" not in dep:
                dep = dep.replace("/", "/msg/", 1)
            types.update(get_types_from_msg(rest, dep))
        else:
            types.update(get_types_from_msg(part, current))
    ts.register({k: v for k, v in types.items() if k not in ts.fielddefs})


def stamp_offset(msgtype: str):
    """Whether a type's CDR starts with a stamp (``std_msgs/Header`` or ``builtin_interfaces/Time``)."""
    fields = typestore().fielddefs[msgtype][1]
    return bool(fields) and fields[0][1][1] in ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")


def stamp_ns(raw) -> int:
    """The nanoseconds of the Time at the start of a CDR message (after the 4-byte encapsulation)."""
    fmt = "<iI" if raw[1] == 1 else ">iI"
    sec, nsec = struct.unpack_from(fmt, raw, 4)
    return sec * 1_000_000_000 + nsec


def decode(msgtype: str, raw):
    return typestore().deserialize_cdr(bytes(raw), msgtype)


def _qos(latched: bool):
    """The graph's QoS (iesp_common.ros.CHAIN_QOS / LATCHED_QOS) as a rosbags Qos."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    unset = QosTime(9223372036, 854775807)   # what rosbag2 writes for "default" durations
    return Qos(history=QosHistory.KEEP_LAST if latched else QosHistory.KEEP_ALL, depth=10 if latched else 0,
               reliability=QosReliability.RELIABLE,
               durability=QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
               deadline=unset, lifespan=unset, liveliness=QosLiveliness.AUTOMATIC,
               liveliness_lease_duration=unset, avoid_ros_namespace_conventions=False)


# ---------------------------------------------------------------------------------- writer

class BagWriter:
    """Write a rosbag2/MCAP bag message by message (serialized CDR in, nothing deserialised).

    ``topics``: {topic: msgtype}; every channel is created at open, so a topic that never got a
    message still shows with count 0. ``write(topic, raw)`` stamps it (see the module doc);
    ``close()`` writes the MCAP summary and ``metadata.yaml`` (idempotent).
    """

    def __init__(self, path, topics: dict, latched=LATCHED_TOPICS, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 compression: str = "zstd", flush_period: float = DEFAULT_FLUSH_PERIOD, fsync: bool = True,
                 scenario_file: str | None = None, custom_data: dict | None = None):
        from mcap.writer import CompressionType, Writer
        from rosbags.rosbag2.metadata import dump_qos_v9

        self.path = Path(path)
        kinds = dict(zip(COMPRESSIONS, (CompressionType.ZSTD, CompressionType.LZ4, CompressionType.NONE)))
        if compression not in kinds:
            raise BagError(f"{self.path}: compression {compression!r}: must be one of {', '.join(kinds)}")
        if not (isinstance(chunk_size, int) and chunk_size in CHUNK_SIZE):
            raise BagError(f"{self.path}: chunk_size {chunk_size!r}: must be a whole number of bytes in [1024, 64 MiB]")
        if self.path.exists():
            raise BagError(f"{self.path}: exists already; a bag is never overwritten (choose a new bag_path)")
        ts = typestore()
        for topic, msgtype in topics.items():
            if msgtype not in ts.fielddefs:
                raise BagError(f"{self.path}: topic {topic}: unknown message type {msgtype!r}")
        try:
            self.path.mkdir(parents=True)
            self.mcap_path = self.path / f"{self.path.name}_0.mcap"
            self._f = open(self.mcap_path, "xb")
        except OSError as e:
            raise BagError(f"{self.path}: cannot create the bag: {e.strerror}") from None
        self.compression = compression
        self.flush_period, self.fsync = flush_period, fsync
        self.custom_data = dict(custom_data or {})
        # the data section's CRC too (in its DataEnd record): damage between the chunks (message
        # indexes, schema and channel records) is found on read (verify_crcs)
        self._w = Writer(self._f, chunk_size=chunk_size, compression=kinds[compression], enable_data_crcs=True)
        self._w.start(profile="ros2", library="iesp_tools.bag (mcap-python)")
        if scenario_file:
            try:
                text = Path(scenario_file).read_text()
            except OSError as e:
                raise BagError(f"{scenario_file}: cannot read the scenario file to embed: {e.strerror}") from None
            self._w.add_metadata(SCENARIO_METADATA, {"path": str(Path(scenario_file).resolve()), "yaml": text})
            self.custom_data["iesp_scenario_file"] = str(Path(scenario_file).resolve())
        self.topics = dict(topics)
        self.latched = set(latched)
        self._schemas, self._channels, self._stamped, self._qos = {}, {}, {}, {}
        for topic, msgtype in topics.items():
            if msgtype not in self._schemas:
                msgdef, _ = ts.generate_msgdef(msgtype, ros_version=2)
                self._schemas[msgtype] = (self._w.register_schema(msgtype, "ros2msg", msgdef.encode()),
                                          ts.hash_rihs01(msgtype))
                self._stamped[msgtype] = stamp_offset(msgtype)
            qos = dump_qos_v9([_qos(topic in self.latched)])
            self._qos[topic] = qos
            self._channels[topic] = self._w.register_channel(
                topic, "cdr", self._schemas[msgtype][0], {"offered_qos_profiles": _yaml_dump(qos)})
        self.counts = {t: 0 for t in topics}
        self.start_ns, self.end_ns = None, None
        self._last_stamp = 0
        self._written_at = self._f.tell()
        self._last_flush = time.monotonic()
        self.closed = False
        self._flush_to_disk()   # header, scenario, schemas: a killed recorder still leaves an MCAP

    def write(self, topic: str, raw, log_time: int | None = None, publish_time: int | None = None):
        msgtype = self.topics[topic]
        if log_time is None:
            log_time = stamp_ns(raw) if self._stamped[msgtype] else self._last_stamp
            log_time = max(0, log_time)
        self._last_stamp = max(self._last_stamp, log_time)
        self._w.add_message(self._channels[topic], log_time, bytes(raw),
                            time.time_ns() if publish_time is None else publish_time, self.counts[topic])
        self.counts[topic] += 1
        self.start_ns = log_time if self.start_ns is None else min(self.start_ns, log_time)
        self.end_ns = log_time if self.end_ns is None else max(self.end_ns, log_time)
        if self._f.tell() != self._written_at:   # the writer closed a chunk: make it durable now
            self._flush_to_disk()

    def poll(self):
        """Close the chunk in progress if it is older than ``flush_period`` (call it from a timer)."""
        if self.flush_period and time.monotonic() - self._last_flush >= self.flush_period:
            self._w.flush()
            self._flush_to_disk()

    def _flush_to_disk(self):
        self._f.flush()
        if self.fsync:
            os.fsync(self._f.fileno())
        self._written_at = self._f.tell()
        self._last_flush = time.monotonic()

    def metadata(self) -> dict:
        start = self.start_ns or 0
        duration = 0 if self.end_ns is None else self.end_ns - start
        total = sum(self.counts.values())
        return {"rosbag2_bagfile_information": {
            "version": 9, "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration}, "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": total,
            "topics_with_message_count": [
                {"topic_metadata": {"name": t, "type": m, "serialization_format": "cdr",
                                    "offered_qos_profiles": self._qos[t],
                                    "type_description_hash": self._schemas[m][1]},
                 "message_count": self.counts[t]} for t, m in self.topics.items()],
            "compression_format": "", "compression_mode": "",
            "relative_file_paths": [self.mcap_path.name],
            "files": [{"path": self.mcap_path.name, "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration}, "message_count": total}],
            "custom_data": {k: str(v) for k, v in self.custom_data.items()} or None,
            "ros_distro": "jazzy"}}

    def close(self):
        if self.closed:
            return
        self.closed = True
        meta = self.metadata()
        self._w.add_metadata("rosbag2", {"serialized_metadata": _yaml_dump(meta["rosbag2_bagfile_information"])})
        self._w.finish()
        self._flush_to_disk()
        self._f.close()
        tmp = self.path / "metadata.yaml.tmp"
        tmp.write_text(_yaml_dump(meta))
        os.replace(tmp, self.path / "metadata.yaml")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _yaml_dump(data) -> str:
    import yaml
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False)


# ---------------------------------------------------------------------------------- reader

@dataclass
class Message:
    topic: str
    msgtype: str
    log_time: int      # ns, sim time (bag time)
    publish_time: int  # ns, wall-clock receive time
    raw: bytes

    def decode(self):
        return decode(self.msgtype, self.raw)


@dataclass
class Bag:
    """An opened bag: where it is, whether it is complete, its topics and what it holds."""
    path: Path                    # the directory (or the .mcap given)
    mcap_path: Path
    complete: bool                # closed cleanly: MCAP summary present (and metadata.yaml for a directory)
    problem: str                  # why it is not complete ('' when complete)
    topics: dict                  # topic -> msgtype
    counts: dict                  # topic -> messages (readable ones for a partial bag)
    start_ns: int
    end_ns: int
    chunks: int
    compression: str
    size: int
    has_metadata_yaml: bool
    metadata: dict = field(default_factory=dict)   # MCAP metadata records: name -> dict
    _partial_msgs: list | None = None

    @property
    def duration_ns(self):
        return max(0, self.end_ns - self.start_ns)

    @property
    def scenario_yaml(self):
        return self.metadata.get(SCENARIO_METADATA)

    def messages(self, topics=None):
        """Messages in bag-time order (ties in recording order), optionally of some topics only."""
        want = None if topics is None else set(topics)
        if self._partial_msgs is not None:
            msgs = sorted(self._partial_msgs, key=lambda m: m.log_time)   # stable: recording order kept
            for m in msgs:
                if want is None or m.topic in want:
                    yield m
            return
        from mcap.reader import make_reader
        with open(self.mcap_path, "rb") as f:
            reader = make_reader(f, validate_crcs=True)   # open_bag verified them; a file changed since fails
            try:
                for schema, channel, msg in reader.iter_messages(topics=None if want is None else list(want),
                                                                 log_time_order=True):
                    yield Message(channel.topic, schema.name, msg.log_time, msg.publish_time, msg.data)
            except Exception as e:   # noqa: BLE001 - any decoding problem names the file
                raise BagError(f"{self.mcap_path}: cannot read its messages: {type(e).__name__}: {e}") from None

    def first(self, topic):
        for m in self.messages([topic]):
            return m.decode()
        return None


#: MCAP record opcodes and sizes the CRC check reads by hand (MCAP spec: Footer, DataEnd)
_OP_DATA_END, _OP_FOOTER = 0x0F, 0x02
_FOOTER_LEN = 1 + 8 + 8 + 8 + 4     # opcode, length, summary_start, summary_offset_start, summary_crc
_DATA_END_LEN = 1 + 8 + 4           # opcode, length, data_section_crc


def verify_crcs(mcap_path: Path, summary) -> list:
    """The CRC problems of a closed MCAP file, one line each (none: every check passed): each
    chunk against its CRC (named with its bag-time range; a chunk that does not decompress counts
    as damaged), the data section's CRC (all bytes up to the DataEnd record: message indexes,
    schema and channel records included; 0 = not written, older bags) and the summary's CRC."""
    import zlib

    from mcap.stream_reader import StreamReader, breakup_chunk

    problems = []
    with open(mcap_path, "rb") as f:
        for i, ci in enumerate(sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)):
            f.seek(ci.chunk_start_offset)
            try:
                chunk = next(iter(StreamReader(io.BytesIO(f.read(ci.chunk_length)), skip_magic=True,
                                               emit_chunks=True).records))
                breakup_chunk(chunk, validate_crc=True)
            except Exception as e:   # noqa: BLE001 - CRC mismatch, a torn record, a failed decompression
                problems.append(f"chunk {i + 1} of {len(summary.chunk_indexes)} (bag time "
                                f"{ci.message_start_time / 1e9:.3f}..{ci.message_end_time / 1e9:.3f} s) is damaged "
                                f"({type(e).__name__}{': ' + excerpt(str(e)) if str(e) else ''})")
        size = f.seek(0, io.SEEK_END)
        f.seek(size - len(MCAP_MAGIC) - _FOOTER_LEN)
        footer = f.read(_FOOTER_LEN)
        if footer[0] != _OP_FOOTER:
            return problems + ["the footer record is damaged"]
        summary_start, _, summary_crc = struct.unpack_from("<QQI", footer, 9)
        if summary_start >= _DATA_END_LEN + len(MCAP_MAGIC):
            f.seek(summary_start - _DATA_END_LEN)
            data_end = f.read(_DATA_END_LEN)
            (data_crc,) = struct.unpack_from("<I", data_end, 9)
            if data_end[0] != _OP_DATA_END:
                problems.append("the data section's end record is damaged")
            elif data_crc != 0:
                f.seek(0)
                if zlib.crc32(f.read(summary_start - _DATA_END_LEN)) != data_crc:
                    problems.append("the data section fails its CRC" + ("" if problems else
                                    " outside every chunk (message indexes, schema or channel records)"))
            if summary_crc != 0:
                f.seek(summary_start)
                if zlib.crc32(f.read(size - len(MCAP_MAGIC) - summary_start - 4)) != summary_crc:
                    problems.append("the summary section fails its CRC")
    return problems


def _find_mcap(path: Path) -> tuple[Path, Path, bool]:
    """(bag directory or file, the .mcap, metadata.yaml exists)."""
    if not path.exists():
        raise BagError(f"{path}: no such file or directory")
    if path.is_dir():
        files = sorted(path.glob("*.mcap"))
        has_meta = (path / "metadata.yaml").is_file()
        if has_meta:
            meta_path = path / "metadata.yaml"
            meta = read_yaml(meta_path, BagError)   # size, UTF-8 and alias limits
            try:
                info = meta["rosbag2_bagfile_information"]
                files = [path / p for p in info["relative_file_paths"]]
                storage = info.get("storage_identifier")
            except Exception as e:   # noqa: BLE001
                raise BagError(f"{meta_path}: not a rosbag2 metadata file ({type(e).__name__}: {excerpt(str(e))})") from None
            for rel, f in zip(info["relative_file_paths"], files):
                if not f.resolve().is_relative_to(path.resolve()):
                    raise BagError(f"{meta_path}: field 'relative_file_paths' = {excerpt(str(rel))}: must name a file "
                                   f"inside the bag's directory")
            if storage != "mcap":
                raise BagError(f"{meta_path}: storage {excerpt(storage)} is not mcap; this tool reads MCAP bags only")
        if not files:
            raise BagError(f"{path}: not a bag: no .mcap file in the directory")
        if len(files) > 1:
            raise BagError(f"{path}: {len(files)} .mcap files; split bags are not supported")
        if not files[0].is_file():
            raise BagError(f"{path}: metadata.yaml names {files[0].name}, which does not exist")
        return path, files[0], has_meta
    return path, path, False


def open_bag(path, partial: bool = False) -> Bag:
    """Open a bag directory (or a bare .mcap). A bag that was not closed (recorder killed, file
    truncated) raises BagError saying what can be recovered, unless ``partial`` is true: then its
    complete chunks are read."""
    from mcap.reader import make_reader
    from mcap.stream_reader import StreamReader, breakup_chunk
    from mcap.records import Chunk, Metadata as McapMetadata
    from mcap.records import Message as McapMessage
    from mcap.records import Channel, Schema

    path = Path(path)
    bag_dir, mcap_path, has_meta = _find_mcap(path)
    size = mcap_path.stat().st_size
    with open(mcap_path, "rb") as f:
        head = f.read(8)
    if head != MCAP_MAGIC:
        raise BagError(f"{mcap_path}: not an MCAP file (starts with {head!r}, expected the MCAP magic {MCAP_MAGIC!r})")
    summary, problem = None, ""
    try:
        with open(mcap_path, "rb") as f:
            summary = make_reader(f).get_summary()
            if summary is None:
                problem = "the MCAP has no summary (not closed by its writer)"
    except Exception:   # noqa: BLE001
        problem = "the MCAP ends without its summary and footer (truncated: writer killed, or file cut)"
    if summary is not None and mcap_path != path and not has_meta:
        problem = "metadata.yaml is missing (the recorder did not close the bag)"
    if summary is not None and not problem:
        damage = verify_crcs(mcap_path, summary)
        if damage:
            problem = "damaged: " + "; ".join(damage)
    metadata = {}
    if summary is not None and not problem:
        with open(mcap_path, "rb") as f:
            try:
                for rec in make_reader(f).iter_metadata():
                    metadata[rec.name] = dict(rec.metadata)
            except Exception as e:   # noqa: BLE001
                raise BagError(f"{mcap_path}: cannot read its metadata records ({type(e).__name__}: {e})") from None
        topics = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        counts = {summary.channels[cid].topic: n for cid, n in summary.statistics.channel_message_counts.items()}
        counts = {t: counts.get(t, 0) for t in topics}
        st = summary.statistics
        comp = {ci.compression for ci in summary.chunk_indexes} - {""}
        return Bag(path, mcap_path, True, "", topics, counts, st.message_start_time if st.message_count else 0,
                   st.message_end_time if st.message_count else 0, st.chunk_count, ",".join(sorted(comp)) or "none",
                   size, has_meta, metadata)

    # not complete: scan the records that are whole, stop at the first torn one
    schemas, channels, msgs, chunks, comp, skipped = {}, {}, [], 0, set(), 0
    torn = ""
    with open(mcap_path, "rb") as f:
        def take(rec):
            nonlocal chunks
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                channels[rec.id] = rec
            elif isinstance(rec, McapMessage):
                ch = channels[rec.channel_id]
                msgs.append(Message(ch.topic, schemas[ch.schema_id].name, rec.log_time, rec.publish_time,
                                    bytes(rec.data)))
            elif isinstance(rec, McapMetadata):
                metadata[rec.name] = dict(rec.metadata)
        try:
            for rec in StreamReader(f, emit_chunks=True).records:
                if isinstance(rec, Chunk):   # whole chunk read: its records are complete
                    try:
                        inner = breakup_chunk(rec, validate_crc=True)
                    except Exception:   # noqa: BLE001 - a damaged chunk: never read as good data, skipped
                        skipped += 1
                        continue
                    chunks += 1
                    comp.add(rec.compression)
                    for r in inner:
                        take(r)
                else:
                    take(rec)
        except Exception as e:   # noqa: BLE001 - the torn tail
            torn = f"{type(e).__name__}: {e}" if str(e) else type(e).__name__
    topics = {c.topic: schemas[c.schema_id].name for c in channels.values() if c.schema_id in schemas}
    counts = {t: 0 for t in topics}
    for m in msgs:
        counts[m.topic] += 1
    start = min((m.log_time for m in msgs), default=0)
    end = max((m.log_time for m in msgs), default=0)
    what = f"{len(msgs)} messages in {chunks} complete chunks, bag time {start / 1e9:.3f}..{end / 1e9:.3f} s" + \
        (f" ({skipped} damaged chunk(s) left out)" if skipped else "")
    if not partial:
        raise BagError(f"{path}: incomplete bag: {problem}; {what} are readable "
                       f"(--partial reads them, 'iesp-bag recover' rewrites them into a complete bag)")
    return Bag(path, mcap_path, False, problem + (f"; torn tail: {torn}" if torn else ""), topics, counts,
               start, end, chunks, ",".join(sorted(comp - {""})) or "none", size, has_meta, metadata, msgs)


def read_rosbags(path, topics=None):
    """Messages of a complete bag through rosbags' AnyReader: [(topic, msgtype, timestamp, raw)]."""
    from rosbags.highlevel import AnyReader
    try:
        with AnyReader([Path(path)], default_typestore=typestore()) as reader:
            conns = [c for c in reader.connections if topics is None or c.topic in topics]
            return [(c.topic, c.msgtype, t, bytes(raw)) for c, t, raw in reader.messages(connections=conns)]
    except Exception as e:   # noqa: BLE001
        raise BagError(f"{path}: rosbags cannot read it: {type(e).__name__}: {e}") from None


def recover(src, dst) -> Bag:
    """Rewrite the readable part of an incomplete bag ``src`` into a new, complete bag ``dst``."""
    return rewrite(open_bag(src, partial=True), dst, custom_data={"recovered_from": str(Path(src).resolve())})


def rewrite(bag: Bag, dst, keep=None, custom_data=None) -> Bag:
    """A new, complete bag ``dst`` with the messages of ``bag`` for which ``keep(message)`` holds
    (all of them by default), its embedded scenario included."""
    sc = bag.scenario_yaml
    w = BagWriter(dst, bag.topics, custom_data=dict(custom_data or {}))
    if sc:
        w._w.add_metadata(SCENARIO_METADATA, sc)   # noqa: SLF001
        w.custom_data["iesp_scenario_file"] = sc.get("path", "")
    for m in bag.messages():
        if keep is None or keep(m):
            w.write(m.topic, m.raw, m.log_time, m.publish_time)
    w.close()
    return open_bag(dst)


# ---------------------------------------------------------------------------------- info

def info(bag: Bag) -> dict:
    return {"path": str(bag.path), "files": [bag.mcap_path.name], "size_bytes": bag.size, "storage": "mcap",
            "complete": bag.complete, "problem": bag.problem, "compression": bag.compression, "chunks": bag.chunks,
            "start_ns": bag.start_ns, "end_ns": bag.end_ns, "duration_s": bag.duration_ns / 1e9,
            "messages": sum(bag.counts.values()),
            "topics": [{"topic": t, "type": m, "count": bag.counts.get(t, 0), "serialization_format": "cdr"}
                       for t, m in bag.topics.items()],
            "scenario": (bag.scenario_yaml or {}).get("path")}


def format_info(d: dict) -> str:
    def size(n):
        for unit in ("B", "KiB", "MiB", "GiB"):
            if n < 1024 or unit == "GiB":
                return f"{n:.1f} {unit}" if unit != "B" else f"{n} B"
            n /= 1024
    lines = [
        f"Files:             {', '.join(d['files'])}",
        f"Bag size:          {size(d['size_bytes'])}",
        f"Storage id:        mcap ({d['compression']} chunks: {d['chunks']})",
        f"Complete:          {'yes' if d['complete'] else 'NO: ' + d['problem']}",
        f"Duration:          {d['duration_s']:.9f}s",
        f"Start:             {d['start_ns'] / 1e9:.9f} s (sim time)",
        f"End:               {d['end_ns'] / 1e9:.9f} s (sim time)",
        f"Messages:          {d['messages']}",
    ]
    if d.get("scenario"):
        lines.append(f"Scenario:          {d['scenario']}")
    w_t = max((len(t["topic"]) for t in d["topics"]), default=0)
    w_m = max((len(t["type"]) for t in d["topics"]), default=0)
    for i, t in enumerate(d["topics"]):
        head = "Topic information: " if i == 0 else " " * 19
        lines.append(f"{head}Topic: {t['topic']:<{w_t}} | Type: {t['type']:<{w_m}} | Count: {t['count']} | "
                     f"Serialization Format: cdr")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------- metrics

def bag_scenario(bag: Bag):
    """The Scenario embedded in the bag (None if it has none)."""
    from iesp_scenario.scenario import ScenarioError, parse_scenario
    rec = bag.scenario_yaml
    if not rec:
        return None
    path = str(rec.get("path") or "?")
    src = f"{bag.path} (scenario {path if len(path) <= 200 else excerpt(path)})"
    # the same size, alias and nesting limits as a scenario file read from disk
    data = read_yaml_text(rec.get("yaml"), f"{src}: metadata '{SCENARIO_METADATA}' field 'yaml'", BagError)
    base = Path(path).parent
    try:
        return parse_scenario(data, source=src, base_dir=base)
    except ScenarioError as e:
        if "car.params_file" not in str(e):
            raise BagError(str(e)) from None
        # the car file of the recording machine is not here; the metrics use only the car's half
        # width (road departure): the shipped saloon's stands in
        data = dict(data, car=dict(data["car"], params_file="saloon.yaml"))
        try:
            return parse_scenario(data, source=src, base_dir=base)
        except ScenarioError as e2:
            raise BagError(str(e2)) from None


@dataclass
class Run:
    """A bag's run: per-sample series (numpy), the metrics Summary, the scenario's events."""
    bag: Bag
    label: str
    summary: object
    series: dict
    events: tuple          # iesp_common.events.EventSpec, from /scenario/events (none in the bag: ())
    trajectory: object
    scenario: object


def analyse(bag: Bag, label: str | None = None) -> Run:
    """Recompute the run's metrics from the bag's ground truth with ``metrics.RunMetrics``, the same
    code and the same samples as the live scenario node (samples up to the scenario's end condition
    when the scenario is embedded; all of them otherwise). Road departures: the embedded scenario's
    lane width and car; without one, the default lane width and the shipped saloon."""
    import numpy as np
    from iesp_autopilot.trajectory import Trajectory

    from iesp_scenario.metrics import RunMetrics
    from iesp_scenario.scenario import DEFAULT_LANE_WIDTH

    for t in ("/scenario/trajectory", "/vehicle/ground_truth"):
        if bag.counts.get(t, 0) == 0:
            raise BagError(f"{bag.path}: no {t} message; the metrics need the required path and the ground truth")
    sc = bag_scenario(bag)
    traj_msg = bag.first("/scenario/trajectory")
    try:
        traj = Trajectory.from_msg(traj_msg)
    except ValueError as e:
        raise BagError(f"{bag.path}: /scenario/trajectory: {e}") from None
    truth = [m for m in bag.messages(["/vehicle/ground_truth"])]
    if sc is not None:
        T = sc.control_period
    else:   # the smallest stamp step; n / 1e9 of an integer n is the double nearest to n ns
        steps = sorted({b.log_time - a.log_time for a, b in zip(truth, truth[1:]) if b.log_time > a.log_time})
        T = steps[0] / 1e9 if steps else 0.005
    period_ns = round(T * 1e9)
    if sc is not None:
        metrics = sc.run_metrics(traj)
    else:
        from iesp_common.config import config_file
        from iesp_vehicle_sim.params import load_vehicle_params
        car = load_vehicle_params(config_file("iesp_vehicle_sim", "saloon.yaml"))
        metrics = RunMetrics(traj, lane_width=DEFAULT_LANE_WIDTH, half_width=car.half_width)
    cols = {k: [] for k in ("t", "x", "y", "beta", "beta_raw", "yaw_rate", "speed", "s", "trajectory_error",
                            "medium_error", "yaw_rate_error", "brake_torque", "inflation", "road_wheel_angle")}
    for m in truth:
        gt = m.decode()
        k = round(stamp_ns_msg(gt.header.stamp) / period_ns)
        t = k * T
        x, y = gt.pose.position.x, gt.pose.position.y
        smp = metrics.update(t, x, y, gt.yaw, gt.yaw_rate, gt.speed, gt.beta)
        for name, v in (("t", t), ("x", x), ("y", y), ("beta", smp.beta), ("beta_raw", gt.beta),
                        ("yaw_rate", gt.yaw_rate), ("speed", gt.speed), ("s", smp.s),
                        ("trajectory_error", smp.trajectory_error), ("medium_error", smp.medium_error),
                        ("yaw_rate_error", smp.yaw_rate_error), ("brake_torque", list(gt.brake_torque)),
                        ("inflation", list(gt.inflation)), ("road_wheel_angle", gt.road_wheel_angle)):
            cols[name].append(v)
        if sc is not None and sc.finished(k, gt.speed):
            break
    series = {k: np.array(v, dtype=float) for k, v in cols.items()}
    for topic, fieldname, key in (("/abs/actuators", "engine_torque_cut", "torque_cut"),
                                  ("/esp/command", "delta_m_yaw", "delta_m_yaw")):
        ts, vs = [], []
        for m in bag.messages([topic]):
            ts.append(m.log_time / 1e9)
            vs.append(getattr(m.decode(), fieldname))
        series[key + "_t"], series[key] = np.array(ts), np.array(vs)
    msg = bag.first("/scenario/events")
    try:
        events = () if msg is None else events_from(msg)
    except ValueError as e:
        raise BagError(f"{bag.path}: /scenario/events: {e}") from None
    if label is None:
        label = f"{sc.name} ({sc.controller})" if sc is not None else Path(bag.path).name
    return Run(bag, label, metrics.summary(), series, events, traj, sc)


def stamp_ns_msg(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def summary_record(run: Run) -> dict:
    """The summary as the scenario node writes it to summary.json (NaN -> null)."""
    s = {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in run.summary.as_dict().items()}
    rec = {"bag": str(run.bag.path), "summary": s}
    if run.scenario is not None:
        rec = {"scenario": run.scenario.name, "file": run.bag.scenario_yaml.get("path"),
               "controller": run.scenario.controller, **rec}
    return rec


# ---------------------------------------------------------------------------------- plots

FIGURES = ("beta_yaw_rate", "trajectory_error", "path", "brakes")


def mark_times(axes, marks):
    """Mark each (time, label) of ``marks`` (the events' starts) on time-series ``axes``: a dotted
    red line on each, the label at the top of the first (one mark per distinct time and label)."""
    for t0, label in dict.fromkeys(marks):
        for a in axes:
            a.axvline(t0, color="r", ls=":", lw=1)
        axes[0].text(t0, axes[0].get_ylim()[1], f" {label}", color="r", va="top", fontsize=8)



def plot(runs: list, out_dir, prefix: str = "") -> list:
    """The figures of one or more runs (several: on the same axes) as PNGs in ``out_dir``:
    ``beta_yaw_rate`` (paper Fig. 13-14), ``trajectory_error`` (Fig. 15: medium and instantaneous),
    ``path`` (x-y with the required path), ``brakes`` (brake torque per wheel, torque cut).
    The events' start times (and places on the path) are marked. Returns the files written."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = []
    title = " vs ".join(r.label for r in runs)

    marks = [[(t0, e.label()) for e in r.events
              if (t0 := e.start_time(r.series["t"], r.series["x"], r.series["y"])) is not None] for r in runs]

    def mark_events(axes):
        mark_times(axes, [m for ms in marks for m in ms])

    def finish(fig, ax, ylabels, name, **legend):
        """Labels, grid, legend and the event marks of a two-row time-series figure, then save it."""
        for a, label in zip(ax, ylabels):
            a.set_ylabel(label)
            a.grid(True, alpha=0.3)
            a.legend(loc="best", **{"fontsize": 8, **legend})
        ax[-1].set_xlabel("t (s)")
        mark_events(ax)
        save(fig, name)

    def save(fig, name):
        fig.suptitle(title)
        fig.tight_layout()
        p = out_dir / f"{prefix}{name}.png"
        fig.savefig(p, dpi=90)
        plt.close(fig)
        files.append(p)

    fig, ax = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for r in runs:
        s = r.series
        ax[0].plot(s["t"], np.degrees(s["beta"]), label=f"{r.label}: max |beta| {r.summary.max_abs_beta_deg:.1f} deg")
        ax[1].plot(s["t"], np.degrees(s["yaw_rate"]), label=f"{r.label}")
    if len(runs) == 1:
        s = runs[0].series
        ax[1].plot(s["t"], np.degrees(s["yaw_rate"] - s["yaw_rate_error"]), "k--", lw=1, label="path V kappa")
    finish(fig, ax, ("beta (deg, unwrapped)", "psi_dot (deg/s)"), "beta_yaw_rate")

    fig, ax = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for r in runs:
        s = r.series
        ax[0].plot(s["t"], s["medium_error"], label=f"{r.label}: mean {r.summary.mean_trajectory_error:.2f} m")
        ax[1].plot(s["t"], s["trajectory_error"], label=f"{r.label}: max |e| {r.summary.max_trajectory_error:.2f} m")
    finish(fig, ax, ("medium trajectory error (m)", "instantaneous error (m, + left)"), "trajectory_error")

    fig, a = plt.subplots(1, 1, figsize=(8, 8))
    traj = runs[0].trajectory
    smax = max(float(np.max(r.series["s"])) if len(r.series["s"]) else 0.0 for r in runs)
    ss = np.linspace(-10.0, min(traj.length, smax + 60.0) + 10.0, 800)   # the path as far as the runs got
    pts = np.array([traj.pose(float(v))[:2] for v in ss])
    a.plot(pts[:, 0], pts[:, 1], "k--", lw=1, label="required path")
    for r, ms in zip(runs, marks):
        s = r.series
        line, = a.plot(s["x"], s["y"], label=r.label)
        for t0, _ in ms:
            i = int(np.argmin(np.abs(s["t"] - t0)))
            a.plot(s["x"][i], s["y"][i], "o", color=line.get_color(), mfc="none")
    if any(marks):
        a.plot([], [], "ko", mfc="none", label="event start")
    a.set_aspect("equal", adjustable="datalim")
    a.set_xlabel("x (m)")
    a.set_ylabel("y (m)")
    a.grid(True, alpha=0.3)
    a.legend(loc="best", fontsize=8)
    save(fig, "path")

    fig, ax = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    styles = ("-", "--", ":", "-.")
    for j, r in enumerate(runs):
        s = r.series
        bt = s["brake_torque"].reshape(-1, 4) if s["brake_torque"].size else np.zeros((0, 4))
        for w in range(4):
            ax[0].plot(s["t"], bt[:, w], ls=styles[j % 4], color=f"C{w}", label=f"{WHEEL_NAMES[w]}" + (f" {r.label}" if len(runs) > 1 else ""))
        ax[1].plot(s["torque_cut_t"], s["torque_cut"], ls=styles[j % 4], label=r.label)
    finish(fig, ax, ("brake torque (N m, actual)", "engine torque cut (%)"), "brakes", fontsize=7, ncol=2)
    return files


# ---------------------------------------------------------------------------------- export

def _field_names(obj, prefix=""):
    out = []
    for name in getattr(obj, "__dataclass_fields__", {}):
        v = getattr(obj, name)
        p = f"{prefix}{name}"
        if hasattr(v, "__dataclass_fields__"):
            out.extend(_field_names(v, p + "."))
        else:
            out.append(p)
    return out


def _get(obj, path):
    import numpy as np
    v = obj
    for part in path.split("."):
        idx = None
        if part.endswith("]") and "[" in part:
            part, _, i = part[:-1].partition("[")
            idx = int(i)
        v = getattr(v, part)
        if idx is not None:
            v = v[idx]
    if hasattr(v, "sec") and hasattr(v, "nanosec"):
        return [v.sec + v.nanosec * 1e-9]
    if isinstance(v, (list, tuple, np.ndarray)):
        return [x.item() if hasattr(x, "item") else x for x in v]
    return [v.item() if hasattr(v, "item") else v]


def export_csv(bag: Bag, topic: str, fields: list, out) -> int:
    """CSV of ``fields`` (dotted paths, ``name[i]`` for one element; an array expands to name[0..n-1])
    of every message on ``topic``; first column the bag time in seconds. Returns the row count."""
    if topic not in bag.topics:
        raise BagError(f"{bag.path}: no topic {topic} (topics: {', '.join(bag.topics)})")
    msgs = bag.messages([topic])
    first = next(msgs, None)
    if first is None:
        raise BagError(f"{bag.path}: topic {topic} has no message")
    obj = first.decode()
    header = ["t"]
    for f in fields:
        try:
            vals = _get(obj, f)
        except (AttributeError, ValueError, IndexError, TypeError):
            raise BagError(f"{bag.path}: topic {topic} ({first.msgtype}) has no field {f!r} "
                           f"(fields: {', '.join(_field_names(obj))})") from None
        header += [f] if len(vals) == 1 else [f"{f}[{i}]" for i in range(len(vals))]
    w = csv.writer(out, lineterminator="\n")
    w.writerow(header)
    n = 0
    for m in [first] + list(msgs):
        o = obj if m is first else m.decode()
        row = [repr(m.log_time / 1e9)]
        for f in fields:
            row += [repr(v) if isinstance(v, float) else str(v) for v in _get(o, f)]
        w.writerow(row)
        n += 1
    return n


def summary_json(run: Run) -> str:
    return json.dumps(summary_record(run), indent=2)


__all__ = ["BagError", "BagWriter", "Bag", "Message", "open_bag", "read_rosbags", "recover", "info", "format_info",
           "analyse", "plot", "export_csv", "summary_record", "GRAPH_TOPICS", "LATCHED_TOPICS", "typestore",
           "stamp_ns", "io"]
