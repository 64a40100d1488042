"""Worker processes that die with the process that started them.

A collector or evaluation worker whose parent is killed with SIGKILL gets no message: without
help it is reparented to PID 1 and keeps its memory (hundreds of MB) until someone kills it.
:func:`die_with_parent`, called first thing in the worker, ties it to its parent:

- on Linux, ``prctl(PR_SET_PDEATHSIG, SIGKILL)``: the kernel kills the worker the moment the
  parent thread that started it exits (both trainer and evaluation start their workers from
  the main thread, so this is when the parent process ends);
- everywhere, a daemon thread that checks once a second whether the parent still exists and
  is still this process's parent (a worker started through a fork server has the server as
  its parent, and other systems have no prctl), and ends the worker with ``os._exit`` when not.

The resource tracker that ``multiprocessing`` starts beside the workers needs nothing: it exits
once every process holding its pipe (parent and workers) is gone.
"""

from __future__ import annotations

import ctypes
import logging
import os
import signal
import sys
import threading
import time

log = logging.getLogger(__name__)

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
WATCH_INTERVAL_S = 1.0
EXIT_CODE = 70  # os.EX_SOFTWARE: the worker ends because its parent is gone


def parent_alive(pid: int) -> bool:
    """Whether process ``pid`` still exists (signal 0 checks without sending anything)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def _set_pdeathsig(sig: int) -> bool:
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _watch(parent_pid: int, interval_s: float) -> None:
    # A dead parent may linger as a zombie (its pid still answers signal 0) until its own
    # parent reaps it, but this process is reparented at once: watch both.
    ppid = os.getppid()
    while parent_alive(parent_pid) and os.getppid() == ppid:
        time.sleep(interval_s)
    os._exit(EXIT_CODE)


def die_with_parent(parent_pid: int, *, interval_s: float = WATCH_INTERVAL_S) -> str:
    """Make this process end when process ``parent_pid`` ends; returns what was armed.

    Call it in the worker, with the parent's pid captured in the parent (``os.getpid()`` there)
    and passed to the worker. Returns ``"prctl+watchdog"`` on Linux, ``"watchdog"`` elsewhere.
    A parent that is already gone ends the worker at once.
    """
    armed = ["prctl"] if _set_pdeathsig(signal.SIGKILL) else []
    if not parent_alive(parent_pid):  # it died before the signal was armed
        os._exit(EXIT_CODE)
    watchdog = threading.Thread(
        target=_watch, args=(parent_pid, interval_s), name="panama-parent-watchdog", daemon=True
    )
    watchdog.start()
    armed.append("watchdog")
    return "+".join(armed)


__all__ = ["die_with_parent", "parent_alive"]
