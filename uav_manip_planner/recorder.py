"""MCAP log of one planning run as a rosbag2 bag folder, readable by Foxglove and by ``ros2 bag play``.

The file follows the MCAP ``ros2`` profile exactly as rosbag2 (Jazzy) writes
it (DESIGN.md, "MCAP log of a run"):

- schema encoding ``ros2msg``: the ``.msg`` text of the type followed by every
  dependency, each after a line of 80 ``=`` and a ``MSG: pkg/Type`` header
  (:mod:`uav_manip_planner.interfaces`);
- message encoding ``cdr`` (serialized with ``mcap_ros2``'s encoder, whose
  output is byte-stable; no rclpy here);
- channel metadata ``offered_qos_profiles`` (YAML, rosbag2 metadata version 9;
  transient local for the latched topics) and ``topic_type_hash``;
- a metadata record ``rosbag2`` with key ``serialized_metadata`` (the bag
  metadata YAML);
- chunked, zstd-compressed, with message indexes and a summary.

Beside the ``.mcap`` the same bag metadata is written as ``metadata.yaml``,
so the folder is a rosbag2 bag (``ros2 bag info DIR``, ``ros2 bag play DIR``).

The messages are those of :mod:`uav_manip_planner.messages` (the planner
node publishes the same ones). Time: waypoint k is at ``start_ns + time_k``;
``start_ns`` defaults to ``DEFAULT_START_NS`` (1 s after the epoch), so the
same document always gives the same file; the planner node passes the time
it answered. Callers may add messages of their own topics (``extra``).

Writing is atomic: each file is written as ``<name>.<pid>-<random>.part`` in the same
directory, fsynced, then renamed. On any error the temporary and the new
files are removed and a ``RecorderError`` with the reason is raised: after
``record_run`` there is a finished bag or none.
"""
from __future__ import annotations

import datetime as _dt
import os
import re
from typing import Any, Dict, List, Optional, Sequence

from . import __version__
from . import files, interfaces, messages
from .messages import DEFAULT_FRAME_ID, DEFAULT_PREFIX, DEFAULT_START_NS, OutMessage, TopicInfo

__all__ = ["RecorderError", "OutMessage", "TopicInfo", "record_run", "write_messages", "run_file_name",
           "RunRecorder", "clean_record_dir", "METADATA_FILE", "qos_profile", "offered_qos_yaml",
           "rosbag2_metadata_yaml"]

METADATA_FILE = "metadata.yaml"

# rosbag2 QoS (metadata version 9 spelling, rmw_qos_*_to_str)
_INFINITE = {"sec": 9223372036, "nsec": 854775807}
ROSBAG2_METADATA_VERSION = 9

MCAP_CHUNK_SIZE = 1024 * 1024


class RecorderError(RuntimeError):
    """Raised when a run cannot be recorded; the message gives the reason."""


# --------------------------------------------------------------------------------------------
# rosbag2 metadata
# --------------------------------------------------------------------------------------------

def qos_profile(latched: bool) -> Dict[str, Any]:
    """One offered QoS profile in rosbag2's metadata-version-9 YAML form."""
    return {
        "history": "keep_last",
        "depth": 1 if latched else 10,
        "reliability": "reliable",
        "durability": "transient_local" if latched else "volatile",
        "deadline": dict(_INFINITE),
        "lifespan": dict(_INFINITE),
        "liveliness": "automatic",
        "liveliness_lease_duration": dict(_INFINITE),
        "avoid_ros_namespace_conventions": False,
    }


def _yaml_dump(data: Any) -> str:
    import yaml

    return yaml.safe_dump(data, default_flow_style=False, sort_keys=False)


def _yaml_load(text: str) -> Any:
    import yaml

    return yaml.safe_load(text)


def offered_qos_yaml(latched: bool) -> str:
    """The channel metadata value ``offered_qos_profiles``: a YAML list of one profile."""
    return _yaml_dump([qos_profile(latched)])


def rosbag2_metadata_yaml(file_name: str, topics: Sequence[TopicInfo], counts: Dict[str, int],
                          first_ns: int, last_ns: int, custom_data: Dict[str, str]) -> str:
    """The ``serialized_metadata`` YAML of the ``rosbag2`` metadata record (BagMetadata, v9)."""
    total = int(sum(counts.values()))
    duration = max(0, int(last_ns) - int(first_ns))
    data = {
        "version": ROSBAG2_METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": int(first_ns)},
        "message_count": total,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t.topic, "type": t.schema, "serialization_format": "cdr",
                                "offered_qos_profiles": [qos_profile(t.latched)],
                                "type_description_hash": interfaces.type_hash(t.schema)},
             "message_count": int(counts.get(t.topic, 0))}
            for t in topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": int(first_ns)},
                   "duration": {"nanoseconds": duration}, "message_count": total}],
        "custom_data": dict(custom_data),
        "ros_distro": interfaces.ROS_DISTRO,
    }
    return _yaml_dump(data)


# --------------------------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------------------------

def write_messages(stream: Any, messages: Sequence[OutMessage], topics: Sequence[TopicInfo],
                   file_name: str, custom_data: Optional[Dict[str, str]] = None) -> str:
    """Write an MCAP (ros2 profile) of ``messages`` to a binary stream; return the bag's metadata.yaml text.

    Every topic of ``topics`` gets a channel (also those without messages);
    a message on another topic is an error.
    """
    from mcap.writer import CompressionType, Writer
    from mcap_ros2 import __version__ as mcap_ros2_version
    from mcap.writer import LIBRARY_IDENTIFIER

    writer = Writer(stream, chunk_size=MCAP_CHUNK_SIZE, compression=CompressionType.ZSTD)
    writer.start(profile="ros2",
                 library=f"uav_manip_planner/{__version__} {LIBRARY_IDENTIFIER} mcap-ros2-support/{mcap_ros2_version}")
    schema_ids: Dict[str, int] = {}
    channel_ids: Dict[str, int] = {}
    for t in topics:
        if t.schema not in schema_ids:
            schema_ids[t.schema] = writer.register_schema(t.schema, "ros2msg",
                                                         interfaces.schema_text(t.schema).encode("utf-8"))
        channel_ids[t.topic] = writer.register_channel(
            topic=t.topic, message_encoding="cdr", schema_id=schema_ids[t.schema],
            metadata={"offered_qos_profiles": offered_qos_yaml(t.latched),
                      "topic_type_hash": interfaces.type_hash(t.schema)})
    counts: Dict[str, int] = {t.topic: 0 for t in topics}
    schema_of = {t.topic: t.schema for t in topics}
    for m in messages:
        if m.topic not in channel_ids:
            raise RecorderError(f"message on unknown topic {m.topic}")
        if schema_of[m.topic] != m.schema:
            raise RecorderError(f"topic {m.topic} has type {schema_of[m.topic]}, message is {m.schema}")
        data = interfaces.cdr_encoder(m.schema)(m.message)
        writer.add_message(channel_id=channel_ids[m.topic], log_time=m.time_ns, publish_time=m.time_ns,
                           sequence=counts[m.topic], data=data)
        counts[m.topic] += 1
    first = min((m.time_ns for m in messages), default=0)
    last = max((m.time_ns for m in messages), default=0)
    serialized = rosbag2_metadata_yaml(file_name, topics, counts, first, last, custom_data or {})
    writer.add_metadata("rosbag2", {"serialized_metadata": serialized})
    writer.finish()
    return _yaml_dump({"rosbag2_bagfile_information": _yaml_load(serialized)})


def _write_atomically(final: str, write) -> None:
    """``write(stream)`` into a temporary file beside ``final`` (:func:`files.part_path`), fsync, rename."""
    tmp = files.part_path(final)
    try:
        with open(tmp, "wb") as stream:
            write(stream)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, final)
    except BaseException:
        _remove(tmp)
        raise


def _remove(*paths: str) -> None:
    for p in paths:
        try:
            os.remove(p)
        except OSError:
            pass


def record_run(path: "os.PathLike[str] | str", document: Dict[str, Any], tree: Optional[Dict[str, Any]] = None,
               step_s: float = 0.5, frame_id: str = DEFAULT_FRAME_ID,
               start_ns: int = DEFAULT_START_NS, *, prefix: str = DEFAULT_PREFIX,
               status: Optional[Dict[str, Any]] = None, extra: Sequence[OutMessage] = (),
               extra_topics: Sequence[TopicInfo] = ()) -> str:
    """Write the bag of one run: the MCAP at ``path`` and ``metadata.yaml`` beside it; return the MCAP's absolute path.

    ``document`` is the plan JSON (DESIGN.md), ``tree`` the tree JSON
    (docs/api.md) or None; the messages are ``messages.plan_messages(document,
    tree, step_s, frame_id, start_ns, prefix, status)``. ``extra``: more
    messages of the caller's own topics, each topic described in
    ``extra_topics`` (a topic not listed there is taken as volatile).
    Atomic: each file is written to ``<name>.<pid>-<random>.part``
    (:func:`files.part_path`; a writer killed mid-write leaves it for
    :func:`files.remove_stale_parts`), fsynced, renamed; on any other failure
    the new files are removed and RecorderError is raised with the reason (an
    existing file at ``path`` is then left as it was).
    """
    final = os.path.abspath(os.fspath(path))
    directory = os.path.dirname(final)
    meta = os.path.join(directory, METADATA_FILE)
    renamed: List[str] = []
    try:
        msgs = messages.plan_messages(document, tree, step_s=step_s, frame_id=frame_id, start_ns=start_ns,
                                      prefix=prefix, status=status)
        topics = messages.topics_of(document, prefix)
        known = {t.topic for t in topics}
        for t in extra_topics:
            if t.topic in known:
                raise RecorderError(f"extra topic {t.topic} is one of the run's own topics")
            known.add(t.topic)
            topics.append(t)
        for m in extra:
            if m.topic not in known:
                known.add(m.topic)
                topics.append(TopicInfo(m.topic, m.schema, False))
        if extra:
            msgs = sorted(list(msgs) + list(extra), key=lambda m: m.time_ns)
        custom = {"generator": f"uav_manip_planner {__version__}",
                  "scenario": str(document.get("scenario", "")),
                  "variant": str(document.get("variant", "")),
                  "success": str(bool(document.get("success", False))).lower(),
                  "reason": str(document.get("reason", "")),
                  "step_s": repr(float(step_s)),
                  "frame_id": frame_id}
        os.makedirs(directory, exist_ok=True)
        name = os.path.basename(final)
        bag = {}

        def write_mcap(stream):
            bag["yaml"] = write_messages(stream, msgs, topics, name, custom)

        _write_atomically(final, write_mcap)
        renamed.append(final)
        _write_atomically(meta, lambda stream: stream.write(bag["yaml"].encode("utf-8")))
        renamed.append(meta)
        files.fsync_dir(directory)
        return final
    except BaseException as e:
        _remove(*renamed)
        if isinstance(e, RecorderError):
            raise RecorderError(f"cannot record {final}: {e}") from e
        if isinstance(e, Exception):
            raise RecorderError(f"cannot record {final}: {type(e).__name__}: {e}") from e
        raise


def _as_utc(when: _dt.datetime) -> _dt.datetime:
    """A datetime in UTC (naive ones are taken as UTC)."""
    if when.tzinfo is None:
        when = when.replace(tzinfo=_dt.timezone.utc)
    return when.astimezone(_dt.timezone.utc)


def run_file_name(scenario: str, variant: Any, request_id: Any,
                  when: Optional[_dt.datetime] = None) -> str:
    """File name of one run: ``<UTC time>_<scenario>_v<variant>_req<id>.mcap``.

    E.g. ``20261212T052900Z_square_on_surface_v1_req3.mcap``. ``when``
    defaults to now (naive datetimes are taken as UTC). Characters other than
    letters, digits, '-', '_' and '.' become '_'.
    """
    when = _dt.datetime.now(_dt.timezone.utc) if when is None else _as_utc(when)
    stamp_text = when.strftime("%Y%m%dT%H%M%SZ")

    def clean(x: Any) -> str:
        return re.sub(r"[^A-Za-z0-9_.-]", "_", str(x)) or "_"

    return f"{stamp_text}_{clean(scenario)}_v{clean(variant)}_req{clean(request_id)}.mcap"


def clean_record_dir(record_dir: str) -> List[str]:
    """Remove what killed writers left in a record_dir: stale ``.part`` files in it and in its bag
    folders (:func:`files.remove_stale_parts`), and bag folders left empty; return the paths removed."""
    removed = files.remove_stale_parts(record_dir)
    try:
        entries = [e for e in os.scandir(record_dir) if e.is_dir(follow_symlinks=False)]
    except OSError:
        return removed
    for entry in entries:
        removed += files.remove_stale_parts(entry.path)
        try:
            if not os.listdir(entry.path):
                os.rmdir(entry.path)
                removed.append(entry.path)
        except OSError:
            pass
    return removed


class RunRecorder:
    """Records each planning request of a node to its own bag folder in ``record_dir``.

    ``record(document, tree, request_id)`` writes the bag folder
    ``record_dir/<stem>/`` holding ``<stem>.mcap`` and ``metadata.yaml``,
    where ``<stem>.mcap`` is ``run_file_name(...)``, and returns the MCAP's
    path. Waypoint 0 is at ``start_ns`` (default: the time of ``when``, now),
    so the log carries real stamps. An empty ``record_dir`` disables
    recording (``record`` returns None). What killed writers left in
    ``record_dir`` is removed first (:func:`clean_record_dir`).
    """

    def __init__(self, record_dir: str, step_s: float = 0.5, frame_id: str = DEFAULT_FRAME_ID,
                 prefix: str = DEFAULT_PREFIX):
        self.record_dir = record_dir
        self.step_s = step_s
        self.frame_id = frame_id
        self.prefix = prefix

    @property
    def enabled(self) -> bool:
        return bool(self.record_dir)

    def record(self, document: Dict[str, Any], tree: Optional[Dict[str, Any]], request_id: Any,
               when: Optional[_dt.datetime] = None, start_ns: Optional[int] = None,
               status: Optional[Dict[str, Any]] = None, extra: Sequence[OutMessage] = (),
               extra_topics: Sequence[TopicInfo] = ()) -> Optional[str]:
        if not self.enabled:
            return None
        if when is None:
            when = _dt.datetime.now(_dt.timezone.utc)
        if start_ns is None:
            start_ns = int(round(_as_utc(when).timestamp() * 1e9))
        name = run_file_name(document.get("scenario", "run"), document.get("variant", ""), request_id, when)
        stem = name[:-len(".mcap")]
        clean_record_dir(self.record_dir)  # of a writer killed before
        return record_run(os.path.join(self.record_dir, stem, name), document, tree, step_s=self.step_s,
                          frame_id=self.frame_id, start_ns=start_ns, prefix=self.prefix, status=status,
                          extra=extra, extra_topics=extra_topics)
