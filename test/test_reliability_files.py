"""Result files: atomic writes, stale ``.part`` files and folder checks (uav_manip_planner/files.py)."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest

from uav_manip_planner import files


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_stale_parts_of_dead_writers_are_removed_and_live_ones_kept(tmp_path):
    dead = tmp_path / f"plan.json.{_dead_pid()}-abcd1234.part"
    live = tmp_path / f"run.mcap.{os.getpid()}-00ff00ff.part"
    legacy = tmp_path / "run.mcap.part"          # the older name, which no writer uses now
    other = tmp_path / "notes.txt"
    for p in (dead, live, legacy, other):
        p.write_bytes(b"x")
    removed = files.remove_stale_parts(str(tmp_path))
    assert sorted(removed) == sorted([str(dead), str(legacy)])
    assert live.exists() and other.exists() and not dead.exists() and not legacy.exists()


def test_atomic_write_replaces_whole_and_leaves_no_part(tmp_path):
    target = tmp_path / "plan.json"
    target.write_bytes(b"old")
    files.atomic_write(str(target), b"new content")
    assert target.read_bytes() == b"new content"
    assert os.listdir(tmp_path) == ["plan.json"]
    mask = os.umask(0o022)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask


def test_part_names_name_the_writer():
    name = files.part_path("/x/run.mcap")
    assert name.startswith(f"/x/run.mcap.{os.getpid()}-") and name.endswith(".part")
    assert files.part_path("/x/run.mcap") != name


@pytest.mark.parametrize("bad,word", [("/proc/x", "cannot create"), ("/proc/self/..", "cannot write"),
                                      ("{file}", "not a directory"), ("{file}/sub", "cannot create")])
def test_unusable_folders_refused(bad, word, tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    path = bad.format(file=f)
    with pytest.raises(ValueError, match=word) as exc:
        files.check_writable_dir(path, "--out")
    assert path in str(exc.value) and "\n" not in str(exc.value)
    assert not list(tmp_path.glob("*.part")) and not list(tmp_path.glob(".probe*"))
