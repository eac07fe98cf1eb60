"""Result files that appear complete or not at all, and folders checked before any work.

- :func:`atomic_write`: the data goes to ``<name>.<pid>-<random>.part`` in the
  same folder, is fsynced and renamed over ``<name>``: a reader (or a process
  killed at any moment) sees the old file, the new one, or none.
- :func:`remove_stale_parts`: ``.part`` files whose writing process is gone
  (killed mid-write) are removed; a live writer's are left alone.
- :func:`check_writable_dir`: a folder is created if needed and a probe
  file written and removed in it, so an unusable place (``/proc/x``, an
  existing file, a path under a file, a read-only file system) is refused
  with one line before planning, not after it.
- :func:`name_part`: a scenario's or variant's name as one file name part, so
  a name such as ``../../etc/x`` or ``/tmp/y`` names a file in the results
  folder, not one outside it.
"""
from __future__ import annotations

import os
import re
import secrets
import tempfile
from typing import List

PART_SUFFIX = ".part"
_PART_RE = re.compile(r"\.(\d+)-[0-9a-f]+\.part$")


def name_part(text: str) -> str:
    """``text`` as one part of a file name: every run of characters other than letters, digits, ``.``,
    ``_`` and ``-`` (path separators among them) becomes ``_``, and leading dots go (no ``..``,
    no hidden file)."""
    return re.sub(r"[^\w.-]+", "_", str(text)).lstrip(".") or "_"


def part_path(path: str) -> str:
    """A temporary name beside ``path`` that tells which process writes it."""
    return f"{path}.{os.getpid()}-{secrets.token_hex(4)}{PART_SUFFIX}"


def fsync_dir(directory: str) -> None:
    """Make a rename or removal in ``directory`` durable (best effort)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write(path: str, data: bytes) -> None:
    """Write a file so that it appears complete or not at all, with the permissions of a plain
    ``open`` (0666 less the umask, which the kernel applies)."""
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    tmp = part_path(os.path.abspath(path))
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def remove_stale_parts(directory: str) -> List[str]:
    """Remove ``*.part`` files in ``directory`` whose writer is no longer running (and those of
    the older ``<name>.part`` form, which no writer uses any more); return the paths removed."""
    removed = []
    try:
        names = os.listdir(directory)
    except OSError:
        return removed
    for name in names:
        if not name.endswith(PART_SUFFIX):
            continue
        m = _PART_RE.search(name)
        if m is not None and _alive(int(m.group(1))):
            continue
        path = os.path.join(directory, name)
        try:
            if os.path.isfile(path):
                os.remove(path)
                removed.append(path)
        except OSError:
            pass
    return removed


def check_writable_dir(path: str, what: str) -> str:
    """Create the folder ``path`` if needed and prove it takes a file; return its absolute path.

    ValueError (one line: ``what``, the path, why) when it is not a folder, cannot be created, or
    refuses a file (``os.access`` is not enough: it says yes for /proc and /sys as root).
    """
    if not path:
        raise ValueError(f"{what} {path!r}: empty")
    full = os.path.abspath(path)
    if os.path.exists(full) and not os.path.isdir(full):
        raise ValueError(f"{what} {path!r}: exists and is not a directory")
    try:
        os.makedirs(full, exist_ok=True)
    except OSError as e:
        raise ValueError(f"{what} {path!r}: cannot create the folder: {e.strerror}") from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".probe.", suffix=PART_SUFFIX, dir=full)
        try:
            os.write(fd, b"probe")
        finally:
            os.close(fd)
            os.unlink(probe)
    except OSError as e:
        raise ValueError(f"{what} {path!r}: cannot write a file in it: {e.strerror}") from None
    return full
