"""A function run in a forked child of the test process, the bytes it returns out: for tests of what a child inherits or does to its own memory."""

from __future__ import annotations

import os
from typing import Callable


def in_child(fn: Callable[[], bytes], size: int) -> bytes:
    """fn() in a child made by os.fork(); the first `size` bytes it returned, read back here."""
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: report and leave without running the test process's cleanup
        try:
            os.write(write, fn())
        finally:
            os._exit(0)
    os.close(write)
    try:
        return os.read(read, size)
    finally:
        os.waitpid(pid, 0)
        os.close(read)
