"""Repair an MCAP file whose writer died (SIGKILL, power loss, full disk): like the
MCAP CLI's `recover` or `ros2 bag reindex`.

    ros2 run efgcl_recording mcap_repair bags/run.mcap [bags/run.repaired.mcap]
    ros2 run efgcl_recording mcap_repair bags/run/          # a split bag folder, like `ros2 bag reindex`

Reads the file front to back without seeking (a killed recorder leaves no
footer, summary or index), keeps every intact record (schemas, channels,
metadata, and the messages of every complete chunk whose CRC and compression
check out) and writes a complete file with summary, indexes and rosbag2's
metadata record that any reader opens. A corrupt chunk is dropped and the
chunks after it are kept. Exit 0 when messages were recovered and only the
torn end of the file (what a SIGKILL leaves) was lost, 1 when a corrupt chunk
was dropped (each is named), 2 when the input holds none or cannot be read.

A split bag folder cut short (SIGKILL, full disk) has no metadata.yaml, so no reader takes it as a bag.
Given the folder, each of its MCAP files that does not open whole is repaired beside it
(``STEM_k.repaired.mcap``; the torn file is kept), and the folder's ``metadata.yaml`` is written from what
the files hold, listing the intact and repaired files in their split order (an existing one is replaced
only with ``--force``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Dict, List, Tuple


def _metadata_of(dst, schemas, channels, counts, messages) -> dict:
    """rosbag2's metadata for what the repaired file holds (so ros2 bag info reads it as a jazzy bag)."""
    from .bag_writer import Channel as BagChannel
    from .bag_writer import FileInfo, rosbag2_metadata
    from .mcap_io import parse_qos_metadata

    bag_channels = {}
    for c in channels.values():  # every channel the file registers, with or without messages
        schema = schemas.get(c.schema_id)
        qos = parse_qos_metadata(c.metadata.get("offered_qos_profiles", ""))
        bag_channels[c.topic] = BagChannel(
            c.topic, schema.name if schema else "", "", qos, c.metadata.get("topic_type_hash", "")
        )
    times = [m.log_time for m in messages if m.channel_id in channels and channels[m.channel_id].topic in counts]
    info = FileInfo(Path(dst), min(times), max(times), sum(counts.values()))
    return rosbag2_metadata(bag_channels, [info], counts)


def repair(src: str, dst: str) -> Tuple[int, Dict[str, int], str, List[str]]:
    """(messages written, messages per topic, why the read stopped, the chunks dropped as corrupt)."""
    from mcap.records import Channel, Chunk, Header, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader, breakup_chunk
    from mcap.writer import CompressionType, Writer

    from .bag_writer import rosbag2_record

    schemas: Dict[int, Schema] = {}
    channels: Dict[int, Channel] = {}
    messages = []
    metadata = []
    dropped: List[str] = []
    profile, library = "", "efgcl_recording mcap_repair"
    stopped = "end of file"

    def take(record) -> None:
        nonlocal profile
        if isinstance(record, Header):
            profile = record.profile
        elif isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            messages.append(record)
        elif isinstance(record, Metadata):
            metadata.append(record)

    with open(src, "rb") as f:
        try:
            # chunks whole: each is checked (CRC, decompression, its records) on its own, so a corrupt one is
            # dropped and the intact ones after it are kept
            for record in StreamReader(f, emit_chunks=True).records:
                if not isinstance(record, Chunk):
                    take(record)
                    continue
                try:
                    inner = breakup_chunk(record, validate_crc=True)
                except Exception as exc:  # a CRC mismatch, a corrupt zstd frame, a torn record inside
                    span = f"{record.message_start_time * 1e-9:.3f}-{record.message_end_time * 1e-9:.3f} s"
                    dropped.append(f"chunk of {span} ({type(exc).__name__})")
                    continue
                for r in inner:
                    take(r)
        except Exception as exc:  # the torn end of the file: everything before it is kept
            stopped = f"{type(exc).__name__} at byte {f.tell()} (a torn chunk or record)"
    if not messages:
        raise ValueError(f"{src}: no intact messages ({stopped}; {len(dropped)} corrupt chunks dropped)")
    with open(dst, "wb") as out:
        writer = Writer(out, compression=CompressionType.ZSTD)
        writer.start(profile=profile, library=library)
        schema_ids = {sid: writer.register_schema(s.name, s.encoding, s.data) for sid, s in schemas.items()}
        channel_ids = {}
        for cid, c in channels.items():
            channel_ids[cid] = writer.register_channel(
                c.topic, c.message_encoding, schema_ids.get(c.schema_id, 0), metadata=c.metadata
            )
        counts: Dict[str, int] = {}
        for m in sorted(messages, key=lambda m: m.log_time):
            if m.channel_id not in channel_ids:
                continue
            writer.add_message(channel_ids[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence)
            topic = channels[m.channel_id].topic
            counts[topic] = counts.get(topic, 0) + 1
        for md in metadata:
            if md.name != "rosbag2":  # the killed file's record (if any) counts messages this one lacks
                writer.add_metadata(md.name, md.metadata)
        writer.add_metadata("rosbag2", rosbag2_record(_metadata_of(dst, schemas, channels, counts, messages)))
        writer.finish()
    return sum(counts.values()), counts, stopped, dropped


def _split_index(path: Path) -> int:
    tail = path.name.removesuffix(".mcap").rsplit("_", 1)[-1]
    return int(tail) if tail.isdigit() else -1


def _opens_whole(path: Path) -> bool:
    """The file has its footer and summary (what a finished writer leaves)."""
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as f:
            return make_reader(f).get_summary() is not None
    except Exception:  # no footer, a torn end: any reader error means it needs repair
        return False


def file_info(path: Path):
    """(channels by topic, FileInfo, messages per topic) of a whole MCAP file, for rosbag2's metadata."""
    from mcap.reader import make_reader

    from .bag_writer import Channel as BagChannel
    from .bag_writer import FileInfo
    from .mcap_io import parse_qos_metadata

    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    stats = summary.statistics
    channels, counts = {}, {}
    for cid, c in summary.channels.items():
        schema = summary.schemas.get(c.schema_id)
        qos = parse_qos_metadata(c.metadata.get("offered_qos_profiles", ""))
        channels[c.topic] = BagChannel(
            c.topic, schema.name if schema else "", "", qos, c.metadata.get("topic_type_hash", "")
        )
        counts[c.topic] = counts.get(c.topic, 0) + (stats.channel_message_counts.get(cid, 0) if stats else 0)
    n = stats.message_count if stats else sum(counts.values())
    start = stats.message_start_time if stats and n else None
    end = stats.message_end_time if stats and n else None
    return channels, FileInfo(path, start, end, n), counts


def reindex(folder: Path, force: bool) -> Tuple[List[Path], List[str], int]:
    """A split bag folder's metadata.yaml from its files (torn ones repaired beside them); (files, notes, corrupt
    chunks dropped). A file with no intact message (the one a kill tore before its first chunk) is left out."""
    import yaml

    from .bag_writer import rosbag2_metadata

    meta = folder / "metadata.yaml"
    if meta.exists() and not force:
        raise ValueError(f"{meta} exists (--force replaces it)")
    sources = sorted((p for p in folder.glob("*.mcap") if not p.name.endswith(".repaired.mcap")), key=_split_index)
    if not sources:
        raise ValueError(f"{folder}: no .mcap files")
    files, notes, channels, per_topic, infos = [], [], {}, {}, []
    corrupt = 0
    for src in sources:
        use = src
        if not _opens_whole(src):
            use = src.with_suffix(".repaired.mcap")
            try:
                n, _, stopped, dropped = repair(str(src), str(use))
            except ValueError as exc:  # a file with no intact message (killed before its first chunk)
                notes.append(f"{src.name}: left out ({exc})")
                continue
            notes.append(f"{src.name}: repaired into {use.name} ({n} messages; read stopped at {stopped})")
            notes += [f"{src.name}: dropped {d}" for d in dropped]
            corrupt += len(dropped)
        chans, info, counts = file_info(use)
        channels.update(chans)
        for topic, k in counts.items():
            per_topic[topic] = per_topic.get(topic, 0) + k
        infos.append(info)
        files.append(use)
    if not files:
        raise ValueError(f"{folder}: no file holds an intact message")
    bag = {"rosbag2_bagfile_information": rosbag2_metadata(channels, infos, per_topic)}
    tmp = meta.with_suffix(".tmp")
    tmp.write_text(yaml.safe_dump(bag, sort_keys=False))
    tmp.replace(meta)
    return files, notes, corrupt


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="mcap_repair", description=__doc__.splitlines()[0])
    parser.add_argument("input")
    parser.add_argument("output", nargs="?", help="default: INPUT with .repaired.mcap")
    parser.add_argument("--force", action="store_true", help="replace an existing output")
    args = parser.parse_args(argv)
    src = Path(args.input)
    if src.is_dir():
        if args.output:
            print("mcap_repair: a bag folder is repaired in place (its metadata.yaml): no OUTPUT", file=sys.stderr)
            return 2
        try:
            files, notes, corrupt = reindex(src, args.force)
        except (ValueError, OSError) as exc:
            print(f"mcap_repair: {exc}", file=sys.stderr)
            return 2
        for note in notes:
            print(f"mcap_repair: {note}")
        print(f"mcap_repair: wrote {src / 'metadata.yaml'}: {len(files)} files ({', '.join(f.name for f in files)})")
        return 1 if corrupt else 0
    dst = Path(args.output) if args.output else src.with_suffix(".repaired.mcap")
    if not src.is_file():
        print(f"mcap_repair: {src} does not exist", file=sys.stderr)
        return 2
    from efgcl_interface.outputs import OutputRefused, check_output

    try:
        check_output(dst, [src], args.force)
    except OutputRefused as exc:
        print(f"mcap_repair: {exc}", file=sys.stderr)
        return 2
    try:
        n, counts, stopped, dropped = repair(str(src), str(dst))
    except (ValueError, OSError) as exc:
        print(f"mcap_repair: {exc}", file=sys.stderr)
        return 2
    print(
        f"mcap_repair: wrote {dst}: {n} messages ({', '.join(f'{t}: {c}' for t, c in sorted(counts.items()))}); "
        f"read stopped at {stopped}"
    )
    if dropped:
        print(f"mcap_repair: dropped {len(dropped)} corrupt chunk(s): {'; '.join(dropped[:10])}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
