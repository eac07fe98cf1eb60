"""What the package's commands share: one line for every error, and the exit codes.

``uav-manip-plan`` (cli.py) and ``uav-manip-fly`` (fly_cli.py): 2 for bad input (argparse's
complaints included, without its usage text), 3 for an internal error (one line;
``UAV_MANIP_TRACEBACK=1`` raises it with its traceback), 130 when interrupted (Ctrl-C), 0 when the
reader of stdout has gone (``| head``).
"""
from __future__ import annotations

import argparse
import os
import sys
from typing import Callable, List, Optional


class Parser(argparse.ArgumentParser):
    """An argument parser whose complaint is one line, "PROG: error: ... (see --help)", exit code 2."""

    def error(self, message: str):
        sys.stderr.write(f"{self.prog}: error: {message} (see --help)\n")
        sys.exit(2)


def folder(text: str) -> str:
    """An argparse type for an output folder: any path but an empty one (which would otherwise stand
    for the default folder without saying so)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: an empty path (leave the option out for the default folder)")
    return text


def fail(prog: str, message) -> int:
    """One line "PROG: error: MESSAGE" on stderr (the message's whitespace runs as single spaces); 2."""
    sys.stderr.write(f"{prog}: error: {' '.join(str(message).split())}\n")
    return 2


def run(prog: str, body: Callable[[Optional[List[str]]], int], argv: Optional[List[str]] = None) -> int:
    """body(argv) with no traceback reaching the user: its exit code, or 130 interrupted, 0 when stdout's
    reader has gone, 3 for any other exception (a bug: one line naming it)."""
    try:
        return body(argv)
    except KeyboardInterrupt:
        sys.stderr.write(f"\n{prog}: interrupted\n")
        return 130
    except BrokenPipeError:  # e.g. `| head`: the reader has gone, which is fine
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as e:  # noqa: BLE001 - a bug: one line, the traceback on request
        if os.environ.get("UAV_MANIP_TRACEBACK"):
            raise
        sys.stderr.write(f"{prog}: {internal_error(e)}\n")
        return 3


def internal_error(e: BaseException) -> str:
    """A bug's one line: "internal error: TYPE: MESSAGE (UAV_MANIP_TRACEBACK=1 shows where)"."""
    return (f"internal error: {type(e).__name__}: {' '.join(str(e).split())[:300]} "
            f"(UAV_MANIP_TRACEBACK=1 shows where)")
