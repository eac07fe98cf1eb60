"""The colcon build of the repository (both packages) and the environment of its install, once a session.

``ros_install`` builds ``uav_manip_planner`` (the repository root) and
``uav_manip_msgs`` (its folder) with the venv's colcon into a temp dir,
with ``AMENT_PREFIX_PATH`` naming the venv (where the ROS wheels put their
share/ folders). ``ros_env`` is the environment ``install/setup.bash``
would give (AMENT_PREFIX_PATH, PYTHONPATH, LD_LIBRARY_PATH of both packages)
plus a random ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST so
runs never cross-talk. It also makes ``uav_manip_msgs`` importable in the
test process (:func:`load_interface_package`). ``NodeProcess`` runs an
installed executable with that environment.
"""
from __future__ import annotations

import ctypes
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path as FsPath

import pytest

REPO = FsPath(__file__).resolve().parents[1]
PKG = "uav_manip_planner"
MSGS = "uav_manip_msgs"
COLCON = FsPath(sys.prefix) / "bin" / "colcon"
SITE = FsPath("lib") / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"


def _split(value: str):
    return [p for p in value.split(os.pathsep) if p]


@pytest.fixture(scope="session")
def ros_install(tmp_path_factory):
    """``colcon build`` of both packages (pip-installed colcon) into a temp dir; the install prefix."""
    if not COLCON.exists():
        pytest.skip(f"no colcon at {COLCON}")
    base = tmp_path_factory.mktemp("colcon")
    cmd = [str(COLCON), "--log-base", str(base / "log"), "build", "--base-paths", str(REPO), str(REPO / MSGS),
           "--build-base", str(base / "build"), "--install-base", str(base / "install")]
    env = dict(os.environ, AMENT_PREFIX_PATH=os.pathsep.join(
        [sys.prefix] + _split(os.environ.get("AMENT_PREFIX_PATH", ""))))
    proc = subprocess.run(cmd, cwd=base, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"colcon build failed:\n{proc.stdout}\n{proc.stderr}"
    install = base / "install"
    for exe in ("planner_node", "scenario_publisher", "plan_client"):
        assert (install / PKG / "lib" / PKG / exe).is_file(), exe
    assert (install / PKG / "share" / PKG / "config" / "planner.yaml").is_file()
    assert (install / PKG / "share" / "ament_index" / "resource_index" / "packages" / PKG).is_file()
    assert (install / MSGS / "share" / "ament_index" / "resource_index" / "packages" / MSGS).is_file()
    assert (install / MSGS / SITE / MSGS / "srv" / "_plan_manipulation.py").is_file()
    return install


def load_interface_package(install: FsPath) -> None:
    """Make the built ``uav_manip_msgs`` importable in this (already running) process.

    The type-support dispatch dlopens ``lib<pkg>__rosidl_typesupport_*.so``
    by name, which the dynamic loader only finds through the
    LD_LIBRARY_PATH of the process start; loading them by full path first
    (RTLD_GLOBAL) makes the later by-name loads find them.
    """
    lib = install / MSGS / "lib"
    pending = sorted(lib.glob("*.so"))
    while pending:  # dependency order is not known: retry until nothing more loads
        failed = []
        for so in pending:
            try:
                ctypes.CDLL(str(so), mode=ctypes.RTLD_GLOBAL)
            except OSError:
                failed.append(so)
        if len(failed) == len(pending):
            raise OSError(f"cannot load {[str(p) for p in failed]}")
        pending = failed
    site = str(install / MSGS / SITE)
    if site not in sys.path:
        sys.path.insert(0, site)


@pytest.fixture(scope="session")
def ros_env(ros_install):
    """The environment of a sourced ``install/setup.bash`` over the venv's ROS wheels, and the domain id."""
    prefixes = [ros_install / PKG, ros_install / MSGS]
    for prefix in prefixes:
        assert (prefix / SITE).is_dir(), prefix
    domain = 1 + (random.SystemRandom().randrange(100) + os.getpid()) % 100
    env = dict(os.environ)
    # hooks of share/<pkg>/hook/*.dsv: prepend each prefix, its site-packages and (interfaces) its lib
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(
        [str(p) for p in prefixes] + [sys.prefix] + _split(os.environ.get("AMENT_PREFIX_PATH", "")))
    env["PYTHONPATH"] = os.pathsep.join(
        [str(p / SITE) for p in prefixes] + _split(os.environ.get("PYTHONPATH", "")))
    env["LD_LIBRARY_PATH"] = os.pathsep.join(
        [str(ros_install / MSGS / "lib")] + _split(os.environ.get("LD_LIBRARY_PATH", "")))
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1",
               RCUTILS_COLORIZED_OUTPUT="0")
    load_interface_package(ros_install)
    saved = {k: os.environ.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    yield {"env": env, "domain": domain, "install": ros_install, "bin": ros_install / PKG / "lib" / PKG}
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


class NodeProcess:
    """An installed executable run as a process, its output in a log file."""

    def __init__(self, ros_env, exe: str, args, log_dir: FsPath, name: str):
        self.log = log_dir / f"{name}.log"
        self._fh = open(self.log, "w")
        self.proc = subprocess.Popen([str(ros_env["bin"] / exe)] + list(args), env=ros_env["env"],
                                     cwd=log_dir, stdout=self._fh, stderr=subprocess.STDOUT)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def signal(self, sig, timeout: float = 5.0):
        """Send ``sig``; return (exit code, seconds to exit)."""
        t0 = time.monotonic()
        self.proc.send_signal(sig)
        try:
            code = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            code = self.proc.wait()
        return code, time.monotonic() - t0

    def stop(self):
        if self.alive():
            self.signal(signal.SIGINT)
        self._fh.close()

    def text(self) -> str:
        self._fh.flush()
        return self.log.read_text()
