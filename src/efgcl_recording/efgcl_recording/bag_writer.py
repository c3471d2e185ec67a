"""The recorder's logic without ROS: which topics, and MCAP files written by a thread of their own.

``TopicFilter`` picks topics as ``ros2 bag record`` does: the listed ones, or all
(``-a``), then ``include`` / ``exclude`` regular expressions. A recorder in a
namespace records, by default, the topics of that namespace only, so two robots
in one domain get one bag each.

``BagWriter`` takes (topic, receive time, CDR bytes) from the subscription side
through a queue and writes them on its own thread in zstd chunks, so a burst
of messages is taken off the DDS queues at once and compression does not
hold up the take loop. It writes the header at once, the open chunk every
``flush_period`` (SIGKILL loses that and what is still queued), splits into numbered files
by size or duration, and ends each file with rosbag2's metadata record
(name ``rosbag2``, key ``serialized_metadata``: the bag's metadata YAML) which
rosbag2's reader uses; a split bag also gets the ``metadata.yaml`` of a
rosbag2 bag folder. A write error (full disk) stops the writer and is
reported once through ``error``.
"""

from __future__ import annotations

import fcntl
import os
import queue
import re
import stat
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import yaml
from mcap.writer import CompressionType, Writer

from efgcl_interface.outputs import OutputRefused, check_output

from .mcap_io import qos_metadata

ROS_DISTRO = "jazzy"
ROSBAG2_METADATA_VERSION = 9  # rosbag2's metadata.yaml version in Jazzy


class TopicFilter:
    """``topics``: explicit names (an empty list: all); ``namespace``: a recorder's own namespace, which
    'all' stays within; ``include`` / ``exclude``: regular expressions searched in the full name."""

    def __init__(self, topics: Sequence[str] = (), namespace: str = "/", include: str = "", exclude: str = ""):
        self.topics = list(topics)
        self.namespace = namespace.rstrip("/") + "/"
        try:
            self.include = re.compile(include) if include else None
            self.exclude = re.compile(exclude) if exclude else None
        except re.error as exc:
            raise ValueError(f"bad topic regular expression: {exc}") from None

    def __call__(self, topic: str) -> bool:
        if self.topics:
            if topic not in self.topics:
                return False
        elif not topic.startswith(self.namespace):
            return False
        if self.include is not None and not self.include.search(topic):
            return False
        return not (self.exclude is not None and self.exclude.search(topic))


@dataclass
class Channel:
    topic: str
    type_name: str
    schema_text: str
    qos_profiles: List[Dict]  # the publishers' offered QoS, as mcap_io.qos_dict makes them
    type_hash: str = ""  # RIHS01_... of the message type, as the publishers announce it
    count: int = 0  # in the whole bag (the sequence number)
    file_count: int = 0  # in the file being written


@dataclass
class FileInfo:
    path: Path
    start_ns: Optional[int] = None
    end_ns: Optional[int] = None
    messages: int = 0


def rosbag2_metadata(channels: Dict[str, Channel], files: List[FileInfo], per_topic: Dict[str, int]) -> Dict:
    """rosbag2's BagMetadata (the `rosbag2_bagfile_information` of metadata.yaml)."""
    starts = [f.start_ns for f in files if f.start_ns is not None]
    ends = [f.end_ns for f in files if f.end_ns is not None]
    start, end = (min(starts), max(ends)) if starts else (0, 0)
    return {
        "version": ROSBAG2_METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": end - start},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(per_topic.values()),
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": c.topic,
                    "type": c.type_name,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": c.qos_profiles,
                    "type_description_hash": c.type_hash,
                },
                "message_count": per_topic.get(c.topic, 0),
            }
            for c in channels.values()
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f.path.name for f in files],
        "files": [
            {
                "path": f.path.name,
                "starting_time": {"nanoseconds_since_epoch": f.start_ns or 0},
                "duration": {"nanoseconds": (f.end_ns or 0) - (f.start_ns or 0)},
                "message_count": f.messages,
            }
            for f in files
        ],
        "custom_data": {},
        "ros_distro": ROS_DISTRO,
    }


def open_exclusive(path: Path, overwrite: bool):
    """The file opened for writing under an exclusive lock, emptied only once the lock is held: an existing
    file is refused unless ``overwrite``, and a file another recorder is writing is refused always (two
    recorders on one path made a file no reader could open)."""
    check_output(path, force=overwrite, flag="overwrite:=true")
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise OutputRefused(f"{path} is being written by another process (it holds the file's lock)") from None
    if stat.S_ISREG(os.fstat(fd).st_mode):  # a device (/dev/full, a pipe) has nothing to empty
        os.ftruncate(fd, 0)
    return os.fdopen(fd, "wb")


def rosbag2_record(metadata: Dict) -> Dict[str, str]:
    """The ``rosbag2`` MCAP metadata record of one file: rosbag2_storage_mcap reads ``serialized_metadata``."""
    return {"serialized_metadata": yaml.safe_dump(metadata, sort_keys=False), "ROS_DISTRO": ROS_DISTRO}


class BagWriter:
    """MCAP files written on a thread of their own. Without splitting the bag is the one file ``path``;
    ``max_bag_size`` (bytes) or ``max_bag_duration`` (s) > 0 make it a rosbag2 bag folder instead:
    ``DIR/STEM_0.mcap``, ``DIR/STEM_1.mcap``, ... and ``DIR/metadata.yaml``, DIR being ``path`` without
    its suffix."""

    def __init__(
        self,
        path: Path,
        chunk_size: int = 1 << 20,
        flush_period: float = 1.0,
        max_bag_size: int = 0,
        max_bag_duration: float = 0.0,
        library: str = "efgcl_recording mcap_recorder",
        overwrite: bool = False,
    ):
        self.path = Path(path)
        self.chunk_size = int(chunk_size)
        self.flush_period_ns = int(flush_period * 1e9)
        self.max_size = int(max_bag_size)
        self.max_duration_ns = int(max_bag_duration * 1e9)
        self.split = self.max_size > 0 or self.max_duration_ns > 0
        self.folder = self.path.with_suffix("") if self.split else self.path.parent
        self.library = library
        self.channels: Dict[str, Channel] = {}
        self.files: List[FileInfo] = []
        self.error: Optional[OSError] = None
        self._queue: "queue.SimpleQueue" = queue.SimpleQueue()
        self._ids: Dict[str, int] = {}  # topic -> channel id in the open file
        self._writer = self._stream = None
        self._closed = False
        self.overwrite = bool(overwrite)
        if self.split and self.folder.exists() and any(self.folder.iterdir()) and not self.overwrite:
            raise OutputRefused(
                f"bag folder {self.folder} exists and is not empty: refusing to replace it (overwrite:=true replaces it)"
            )
        self.folder.mkdir(parents=True, exist_ok=True)
        self._open_file()  # the header reaches the disk now: a recorder killed at once leaves a valid start
        self._thread = threading.Thread(target=self._run, name="mcap_writer", daemon=True)
        self._thread.start()

    # ------------------------------------------------------ subscription side
    def add_channel(
        self, topic: str, type_name: str, schema_text: str, qos_profiles: List[Dict], type_hash: str = ""
    ) -> None:
        self._queue.put(Channel(topic, type_name, schema_text, list(qos_profiles), type_hash))

    def put(self, topic: str, receive_ns: int, data: bytes) -> None:
        self._queue.put((topic, [(receive_ns, data)]))

    def put_batch(self, topic: str, messages: List) -> None:
        """[(receive_ns, data), ...] of one topic, in order."""
        self._queue.put((topic, messages))

    def close(self, timeout: float = 30.0) -> None:
        """Write what is queued, finish the file (summary, index, rosbag2 metadata), end the thread."""
        if not self._closed:
            self._closed = True
            self._queue.put(None)
            self._thread.join(timeout)

    @property
    def per_topic(self) -> Dict[str, int]:
        """Messages written per topic, in the whole bag."""
        return {topic: channel.count for topic, channel in self.channels.items()}

    @property
    def backlog(self) -> int:
        return self._queue.qsize()

    # ------------------------------------------------------------ writer side
    def _file_path(self) -> Path:
        if not self.split:
            return self.path
        return self.folder / f"{self.path.stem}_{len(self.files)}{self.path.suffix or '.mcap'}"

    def _open_file(self) -> None:
        info = FileInfo(self._file_path())
        self._stream = open_exclusive(info.path, self.overwrite)
        self._writer = Writer(self._stream, chunk_size=self.chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library=self.library)
        self._writer.flush()
        self.files.append(info)
        self._ids = {}
        self._schemas: Dict[str, int] = {}
        for channel in self.channels.values():
            self._register(channel)

    def _register(self, channel: Channel) -> None:
        if channel.type_name not in self._schemas:
            self._schemas[channel.type_name] = self._writer.register_schema(
                name=channel.type_name, encoding="ros2msg", data=channel.schema_text.encode()
            )
        self._ids[channel.topic] = self._writer.register_channel(
            topic=channel.topic,
            message_encoding="cdr",
            schema_id=self._schemas[channel.type_name],
            # the keys rosbag2_storage_mcap writes and reads back (mcap_storage.cpp)
            metadata={"offered_qos_profiles": qos_metadata(channel.qos_profiles), "topic_type_hash": channel.type_hash},
        )

    def _finish_file(self) -> None:
        info = self.files[-1]
        metadata = rosbag2_metadata(self.channels, [info], {t: c.file_count for t, c in self.channels.items()})
        self._writer.add_metadata("rosbag2", rosbag2_record(metadata))
        self._writer.finish()
        self._stream.close()
        for channel in self.channels.values():
            channel.file_count = 0

    def _rotate_if_due(self, receive_ns: int) -> bool:
        """Finish the file and open the next when it is full; True if it did."""
        info = self.files[-1]
        if info.messages == 0:
            return False
        if (self.max_size > 0 and self._stream.tell() >= self.max_size) or (
            self.max_duration_ns > 0 and receive_ns - info.start_ns >= self.max_duration_ns
        ):
            self._finish_file()
            self._open_file()
            return True
        return False

    def _write(self, topic: str, messages: List) -> None:
        channel, info = self.channels[topic], self.files[-1]
        add = self._writer.add_message
        for receive_ns, data in messages:
            if self.split and self._rotate_if_due(receive_ns):
                info, add = self.files[-1], self._writer.add_message
            add(self._ids[topic], log_time=receive_ns, data=data, publish_time=receive_ns, sequence=channel.count)
            channel.count += 1
            channel.file_count += 1
            if info.start_ns is None:
                info.start_ns = receive_ns
            info.end_ns = receive_ns
            info.messages += 1

    def _run(self) -> None:
        last_flush = time.monotonic_ns()
        try:
            while True:
                try:
                    item = self._queue.get(timeout=0.1)
                except queue.Empty:
                    item = ()
                if item is None:
                    break
                if isinstance(item, Channel):
                    self.channels[item.topic] = item
                    self._register(item)
                elif item:
                    self._write(*item)
                now = time.monotonic_ns()
                if now - last_flush > self.flush_period_ns:
                    self._writer.flush()
                    last_flush = now
            self._finish_file()
            if self.split:
                bag = {"rosbag2_bagfile_information": rosbag2_metadata(self.channels, self.files, self.per_topic)}
                (self.folder / "metadata.yaml").write_text(yaml.safe_dump(bag, sort_keys=False))
        except OSError as exc:
            self.error = exc
            try:
                self._stream.close()
            except OSError:
                pass
