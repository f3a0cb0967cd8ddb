"""A function, its arguments and a budget in; its result, computed in a forked child process that is killed at the budget, out.

The authoring server runs every request's real work (loading an avatar,
compiling a script) this way, so one hostile request can never stall the
others: the child gets RLIMIT_CPU seconds of CPU (the kernel stops it with
SIGXCPU/SIGKILL) and RLIMIT_AS bytes of address space beyond what it
inherits (a MemoryError), and the parent, which only waits on a pipe, kills
it with SIGKILL when the wall-clock budget (CPU budget x WALL_FACTOR, for a
machine whose cores are shared) runs out. The child inherits the parent's
memory by fork, so the loaded avatars cost nothing to hand over; the result
comes back pickled. A budget overrun is a StepError, never a hang.
spares.py runs its children, forked ahead of their calls, through the same
two halves (`answer` in the child, `collect` in the parent) and `limit`.
"""

from __future__ import annotations

import os
import pickle
import resource
import select
import signal
import time
from dataclasses import dataclass
from typing import Callable

from ..diagnostics import StepError, fail

WALL_FACTOR = 4.0  # wall seconds per CPU second before the parent kills the child


@dataclass(frozen=True)
class Budget:
    cpu_s: int = 20  # CPU seconds of the child (RLIMIT_CPU)
    memory_bytes: int = 1536 * 1024 * 1024  # address space the child may add to what it inherits


def run(fn: Callable, *args, budget: Budget = Budget()):
    """fn(*args) in a child process; its StepError is raised here; an overrun is a StepError."""
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: compute, send, exit without running the parent's cleanup
        code = 0
        try:
            # Only the pipe: a child holding the server's sockets would keep closed connections open.
            close_all_but(write_fd)
            limit(budget)
            answer(fn, args, budget, write_fd)
        except BaseException:  # noqa: BLE001 - nothing may escape a forked child
            code = 1
        os._exit(code)
    os.close(write_fd)
    return collect(read_fd, pid, budget, lambda pid: os.waitpid(pid, 0)[1])


def answer(fn: Callable, args: tuple, budget: Budget, write_fd: int) -> None:
    """The child's side: fn(*args), its StepError or its overrun, pickled down `write_fd` (which is closed)."""
    try:
        payload = (True, fn(*args))
    except StepError as err:
        payload = (False, err.diagnostics)
    except MemoryError:
        payload = (False, fail(f"the request needed more than {budget.memory_bytes >> 20} MiB "
                               "of memory").diagnostics)
    except RecursionError:
        payload = (False, fail("the request nests too deeply to compute").diagnostics)
    data = pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL)
    with os.fdopen(write_fd, "wb") as out:
        out.write(data)


def collect(read_fd: int, pid: int, budget: Budget, reap: Callable[[int], object]):
    """The parent's side: the child's result (read_fd is closed), or a StepError saying which budget it overran.

    `reap(pid)` is called once the child has sent its whole result: it may wait for the exit or
    leave it for later (a child's exit need not hold up its answer)."""
    try:
        data = _read_until(read_fd, pid, budget.cpu_s * WALL_FACTOR)
    finally:
        os.close(read_fd)
    if data is None:
        os.waitpid(pid, 0)
        raise fail(f"the request took more than {budget.cpu_s * WALL_FACTOR:g} s and was stopped",
                   hint="a runaway script or avatar; the server's other requests go on")
    if not data:
        status = os.waitpid(pid, 0)[1]
        why = "its CPU budget" if os.WIFSIGNALED(status) and os.WTERMSIG(status) in (
            signal.SIGXCPU, signal.SIGKILL) else "its memory budget or failed"
        raise fail(f"the request exceeded {why} ({budget.cpu_s} s of CPU) and was stopped",
                   hint="a runaway script or avatar; the server's other requests go on")
    reap(pid)
    ok, value = pickle.loads(data)
    if not ok:
        raise StepError(value)
    return value


def close_all_but(*keep: int) -> None:
    """Close every file descriptor from 3 up except `keep`."""
    low = 3
    for fd in sorted(keep):
        os.closerange(low, fd)
        low = fd + 1
    os.closerange(low, _max_fd())


def _max_fd() -> int:
    soft = resource.getrlimit(resource.RLIMIT_NOFILE)[0]
    return soft if 0 < soft < 1 << 16 else 1 << 16


def limit(budget: Budget, cpu_used_s: int = 0) -> None:
    """The budget from now on: `cpu_used_s`, the CPU seconds this process has already had, is not the request's."""
    cpu = cpu_used_s + budget.cpu_s
    resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 1))
    inherited = _address_space()
    if inherited:
        cap = inherited + budget.memory_bytes
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))


def _address_space() -> int:
    """This process's virtual size in bytes (Linux /proc), or 0 when unknown."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError):
        pass
    return 0


def _read_until(fd: int, pid: int, wall_s: float) -> bytes | None:
    """Everything the child writes, or None after killing it at the wall-clock budget."""
    chunks, deadline = [], time.monotonic() + wall_s
    while True:
        left = deadline - time.monotonic()
        ready, _, _ = select.select([fd], [], [], max(left, 0))
        if not ready:
            os.kill(pid, signal.SIGKILL)
            return None
        chunk = os.read(fd, 1 << 20)
        if not chunk:
            return b"".join(chunks)
        chunks.append(chunk)
