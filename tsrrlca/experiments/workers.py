"""Worker processes that end when their parent dies.

``reproduce`` runs its jobs in a pool of spawned worker processes. Killed with SIGKILL, the parent
cannot stop them, and each would go on computing (and holding some 200 MB) for minutes, the
resource tracker with them. :func:`die_with_parent` is the pool's initializer: on Linux it asks
the kernel for SIGKILL when the parent dies (``prctl(PR_SET_PDEATHSIG)``), elsewhere a daemon
thread watches the parent's process id. Once the workers are gone the resource tracker reads the
end of its pipe and ends too.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time

#: ``PR_SET_PDEATHSIG`` of ``<linux/prctl.h>``.
PR_SET_PDEATHSIG = 1
#: How often (s) the watching thread looks at the parent where prctl is not available.
WATCH_PERIOD = 1.0


def die_with_parent(parent: int) -> None:
    """End this process (SIGKILL) when process ``parent``, which started it, ends. Called
    first thing in a worker; if the parent is gone already, the worker ends at once."""
    if sys.platform.startswith("linux") and _set_parent_death_signal(signal.SIGKILL):
        if os.getppid() != parent:  # the parent died before the request was made
            os._exit(1)
        return
    threading.Thread(target=_watch, args=(parent,), name="watch-parent", daemon=True).start()


def _set_parent_death_signal(signum: int) -> bool:
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(signum), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _watch(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(WATCH_PERIOD)
    os._exit(1)
