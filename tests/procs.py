"""Process checks the reliability tests share (Linux /proc; no psutil or pgrep needed)."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path


def alive(pid: int) -> bool:
    """Whether ``pid`` exists and is not a zombie."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def children(pid: int) -> list[int]:
    """Live processes whose parent is ``pid``."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(entry.name))
    return out


def processes() -> list[tuple[int, str]]:
    """(session id, command line) of every live process."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
                out.append((os.getsid(int(entry.name)), cmd))
            except (OSError, ProcessLookupError):
                continue
    return out


def session_members(sid: int) -> list[str]:
    """Command lines of the live processes of session ``sid``."""
    return [cmd for s, cmd in processes() if s == sid]


def sigkill_leaves_none(proc: subprocess.Popen, workers: list[int], timeout_s: float = 10.0
                        ) -> list[int]:
    """SIGKILL ``proc``; the ``workers`` still alive ``timeout_s`` later (none is the point).
    Whatever this test started and is left is killed afterwards by :func:`kill_all`."""
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    deadline = time.monotonic() + timeout_s
    while (left := [p for p in workers if alive(p)]) and time.monotonic() < deadline:
        time.sleep(0.1)
    return left


def kill_all(proc: subprocess.Popen, workers: list[int]) -> None:
    """Kill ``proc`` and ``workers`` if still alive (only what the test started)."""
    for pid in [proc.pid, *workers]:
        if alive(pid):
            os.kill(pid, signal.SIGKILL)
    proc.wait()
