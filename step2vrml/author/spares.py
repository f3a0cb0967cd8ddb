"""Calls (a function and its arguments) in; each one's result, computed by a child of this warm process forked ahead of it and held to worker.py's budgets, out.

Decision (issue 12, the resident compiler's latency): a child forked per
call (worker.run) spends much of a small request on what is not the
request: the fork, the child's exit, and the copy-on-write faults of its
first milliseconds, ~4,600 for one sign (every object a compile reads has
its reference count written, so every page it reads is copied). A
`Spares` pool forks its children before the calls come. Each spare, while
it waits, takes the write faults of the pages a call is known to write
(`learn`: the pages a trial child of this process copied, read from
/proc/self/pagemap; `write_pages`: madvise MADV_POPULATE_WRITE, which
leaves the bytes alone), then blocks on its pipe. A call goes to the
oldest ready spare (the function and arguments pickled; an object `share`d
before the spare was forked goes as a reference to the spare's own
inherited copy). Once it has answered, a thread of the pool forks the
replacement: not while the call computes, where on a busy or one-core
machine the replacement's pre-fault would slow it; and a spare forked
while some call is computing does not pre-fault (under a stream of
concurrent calls its CPU, ~20 % more than the faults it saves, would slow
them down; such a spare saves the fork and the exit only).

Isolation is kept: each spare answers one call and exits, so every call
starts from the state the warm process had when it forked that spare, and
nothing a call does reaches another. The warm process must not change
what its spares inherit: a shared object is not mutated after `share`
(sharing retires the spares forked before it). Budgets are worker.py's,
counted from the call: RLIMIT_CPU is the whole seconds of CPU the spare
has already had (none: its preparation takes milliseconds) plus the
call's budget, RLIMIT_AS its address space then plus the call's memory,
and the parent kills it at the wall-clock deadline. A spare that died
while waiting is skipped (its receipt for the call never comes); when
none is left (more calls at once than spares) the call forks its own
child. The price: the pre-fault copies some pages a given call would not
have written, and a waiting spare holds its copied pages (~19 MB); the
count is one per core by default. bench/resident.py prints the wall
latency and, beside it, the CPU per request including the spare's
preparation.
"""

from __future__ import annotations

import bisect
import errno
import fcntl
import io
import os
import pickle
import resource
import select
import signal
import struct
import threading
import time
import weakref
from dataclasses import dataclass
from typing import Callable, Iterable

from ..diagnostics import fail
from .worker import WALL_FACTOR, Budget, answer, close_all_but, collect, limit

PAGE = resource.getpagesize()
RESULT_PIPE_BYTES = 1 << 20  # the result pipe's buffer (Linux's default pipe-max-size)
READY_WAIT_S = 2.0  # how long a call waits for a spare still pre-faulting before it tries the next
_READY = struct.Struct("<dq")  # a spare's first words: the CPU seconds and page faults its preparation took
_PRESENT, _EXCLUSIVE = 1 << 63, 1 << 56  # /proc/PID/pagemap: the page is in memory; mapped only here
_POPULATE_WRITE = 23  # madvise(2) MADV_POPULATE_WRITE (Linux 5.14)


@dataclass
class _Spare:
    pid: int
    calls: int  # write end of the pipe the call goes down
    results: int  # read end of the pipe the result comes up
    generation: int  # the pool's share generation when it was forked
    prefaulted: bool  # it writes the learnt pages before it says it is ready


class Spares:
    """`count` children of this process kept forked and pre-faulted, each answering one `run` call."""

    def __init__(self, count: int | None = None, pages: tuple[tuple[int, int], ...] = ()) -> None:
        self.count = max(1, _cores() if count is None else count)
        self.pages = pages  # (start address, page count) runs each spare writes while it waits
        self._in_flight = 0  # calls computing now: a spare forked meanwhile does not pre-fault
        self._lock = threading.Lock()
        self._changed = threading.Condition(self._lock)  # a call handed out, a spare added, the pool closed
        self._spares: list[_Spare] = []  # oldest first
        self._shared: weakref.WeakValueDictionary = weakref.WeakValueDictionary()  # id -> object
        self._generation = 0
        self._unreaped: list[int] = []  # children that sent their result and had not exited yet
        self._closed = False
        self.forked_on_demand = 0  # calls that found no spare
        self.calls = 0  # calls handed to a child, and what those children spent before their call:
        self.prepared_cpu_s = 0.0  # CPU seconds (fork's aftermath, the pre-fault)
        self.prepared_faults = 0  # page faults
        self.prefaulted_calls = 0  # calls whose child had pre-faulted
        self.fill()
        self._wanted = threading.Event()  # a call has taken a spare: the filler forks its replacement
        threading.Thread(target=self._filler, name="step2vrml-spares", daemon=True).start()

    # ------------------------------------------------------------ the parent's side

    def share(self, obj: object) -> None:
        """Let calls pass `obj` by reference to the spares' inherited copy; spares forked before now are retired."""
        with self._lock:
            self._shared[id(obj)] = obj
            self._generation += 1
            old, self._spares = self._spares, []
        for spare in old:
            self._retire(spare)
        self.fill()

    def run(self, fn: Callable, *args, budget: Budget = Budget()):
        """fn(*args) in a spare; its StepError is raised here; an overrun is a StepError (worker.run's)."""
        self.reap()
        data = self._pickle(fn, args, budget)
        deadline = time.monotonic() + budget.cpu_s * WALL_FACTOR
        for _ in range(self.count + 2):
            spare = self._take()
            try:  # its report says it is ready; the call goes down; its receipt says it has the call
                report = _read_exactly(spare.results, _READY.size, min(deadline, time.monotonic() + READY_WAIT_S))
                _send(spare.calls, data, deadline)
                _read_exactly(spare.results, 1, deadline)
                break
            except (BrokenPipeError, TimeoutError, EOFError):  # it died waiting (or hangs): the next one
                self._retire(spare)
        else:
            raise fail("the server could not start a process for the request")
        os.close(spare.calls)
        self._note(report, spare.prefaulted)
        try:
            return collect(spare.results, spare.pid, budget, self._reap_one)
        finally:  # the replacement is made after the call, not beside it: on a busy (or one-core)
            with self._lock:  # machine its pre-fault would slow the call down
                self._in_flight -= 1
            self._wanted.set()

    def _note(self, report: bytes, prefaulted: bool) -> None:
        cpu_s, faults = _READY.unpack(report)
        with self._lock:
            self._in_flight += 1
            self.calls += 1
            self._changed.notify_all()
            self.prefaulted_calls += prefaulted
            self.prepared_cpu_s += cpu_s
            self.prepared_faults += faults

    def fill(self) -> None:
        """Fork spares until there are `count`; they pre-fault unless a call is computing (its CPU comes first)."""
        with self._lock:
            while not self._closed and len(self._spares) < self.count:
                self._spares.append(self._fork(prefault=self._in_flight == 0))
            self._changed.notify_all()

    def _filler(self) -> None:
        while not self._closed:
            self._wanted.wait()
            self._wanted.clear()
            self.fill()

    def reap(self, wait: bool = False) -> None:
        """Collect the exit of children that have sent their results (all of them, waiting, with `wait`)."""
        with self._lock:
            pids, self._unreaped = self._unreaped, []
        for pid in pids:
            if os.waitpid(pid, 0 if wait else os.WNOHANG)[0] == 0:
                with self._lock:
                    self._unreaped.append(pid)

    def close(self) -> None:
        """Stop every waiting spare and reap every child."""
        with self._lock:
            self._closed = True
            self._changed.notify_all()
            old, self._spares = self._spares, []
        self._wanted.set()  # the filler sees the pool closed and ends
        for spare in old:
            self._retire(spare)
        self.reap(wait=True)

    def wait_calls(self, n: int) -> None:
        """Block until `n` calls have been handed to a child (or the pool is closed)."""
        with self._changed:
            self._changed.wait_for(lambda: self._closed or self.calls >= n)

    def wait_full(self) -> None:
        """Block until the filler has forked a spare for every one taken (or the pool is closed)."""
        with self._changed:
            self._changed.wait_for(lambda: self._closed or len(self._spares) >= self.count)

    def pids(self) -> list[int]:
        """The waiting spares' process ids, oldest first."""
        with self._lock:
            return [s.pid for s in self._spares]

    def _take(self) -> _Spare:
        """The oldest spare that is ready (else the oldest), or a child forked now when none is left."""
        with self._lock:
            stale = [s for s in self._spares if s.generation != self._generation]
            self._spares = [s for s in self._spares if s.generation == self._generation]
            if self._spares:
                ready = set(select.select([s.results for s in self._spares], [], [], 0)[0])
                spare = next((s for s in self._spares if s.results in ready), self._spares[0])
                self._spares.remove(spare)
            else:
                self.forked_on_demand += 1
                spare = self._fork(prefault=False)
        for old in stale:
            self._retire(old)
        return spare

    def _pickle(self, fn: Callable, args: tuple, budget: Budget) -> bytes:
        out = io.BytesIO()
        _Pickler(out, self._shared).dump((fn, args, budget))
        return out.getvalue()

    def _retire(self, spare: _Spare) -> None:
        """Stop a spare that will not be used (killed, so reaped at once)."""
        for fd in (spare.calls, spare.results):
            try:
                os.close(fd)
            except OSError:  # already closed (its call was sent)
                pass
        try:
            os.kill(spare.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        os.waitpid(spare.pid, 0)

    def _reap_one(self, pid: int) -> None:
        """Reap a child that has sent its result, or leave it to `reap`: its exit is not the caller's to wait for."""
        if os.waitpid(pid, os.WNOHANG)[0] == 0:
            with self._lock:
                self._unreaped.append(pid)

    # ------------------------------------------------------------ the child's side

    def _fork(self, prefault: bool) -> _Spare:
        calls_r, calls_w = os.pipe()
        results_r, results_w = os.pipe()
        try:  # one sign's .wrl (~260 kB) goes up in one write, not in 64 kB turns of the two processes
            fcntl.fcntl(results_w, fcntl.F_SETPIPE_SZ, RESULT_PIPE_BYTES)
        except (AttributeError, OSError):  # not Linux, or above /proc/sys/fs/pipe-max-size
            pass
        pid = os.fork()
        if pid == 0:
            code = 0
            try:
                close_all_but(calls_r, results_w)
                self._serve_one(calls_r, results_w, prefault)
            except BaseException:  # noqa: BLE001 - nothing may escape a forked child
                code = 1
            os._exit(code)
        os.close(calls_r)
        os.close(results_w)
        os.set_blocking(calls_w, False)  # _send keeps the deadline even when the spare stops reading
        return _Spare(pid, calls_w, results_r, self._generation, prefault)

    def _serve_one(self, calls: int, results: int, prefault: bool) -> None:
        if prefault:
            write_pages(self.pages)
        used = resource.getrusage(resource.RUSAGE_SELF)
        os.write(results, _READY.pack(used.ru_utime + used.ru_stime, used.ru_minflt))
        data = _receive(calls)
        if data is None:  # the pool closed without a call
            return
        os.write(results, b"+")  # the receipt: from here a failure is the call's
        fn, args, budget = _Unpickler(io.BytesIO(data), self._shared).load()
        used = resource.getrusage(resource.RUSAGE_SELF)  # the preparation's (well under a second): the call
        limit(budget, int(used.ru_utime + used.ru_stime))  # gets the budget less that, as a forked child did
        answer(fn, args, budget, results)


def _cores() -> int:
    """The CPUs this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


class _Pickler(pickle.Pickler):
    """Pickles shared objects as their id (the spare has them), everything else by value."""

    def __init__(self, file, shared) -> None:
        super().__init__(file, pickle.HIGHEST_PROTOCOL)
        self.shared = shared

    def persistent_id(self, obj):
        key = id(obj)
        return key if self.shared.get(key) is obj else None


class _Unpickler(pickle.Unpickler):
    def __init__(self, file, shared) -> None:
        super().__init__(file)
        self.shared = shared

    def persistent_load(self, pid):
        return self.shared[pid]


def _send(fd: int, data: bytes, deadline: float) -> None:
    """The call down the pipe, its length first; TimeoutError when the spare does not read it in time."""
    view = memoryview(len(data).to_bytes(8, "little") + data)
    while view:
        if not select.select([], [fd], [], max(deadline - time.monotonic(), 0))[1]:
            raise TimeoutError
        try:
            view = view[os.write(fd, view):]
        except BlockingIOError:  # the pipe filled between select and write
            pass


def _read_exactly(fd: int, size: int, deadline: float) -> bytes:
    """`size` bytes from the pipe; EOFError when it closes first, TimeoutError at the deadline."""
    data = b""
    while len(data) < size:
        if not select.select([fd], [], [], max(deadline - time.monotonic(), 0))[0]:
            raise TimeoutError
        chunk = os.read(fd, size - len(data))
        if not chunk:
            raise EOFError
        data += chunk
    return data


def _receive(fd: int) -> bytes | None:
    """The call the parent sent, or None at end of file."""
    want, chunks, got = None, [], 0
    while want is None or got < want + 8:
        chunk = os.read(fd, 1 << 20)
        if not chunk:
            return None
        chunks.append(chunk)
        got += len(chunk)
        if want is None and got >= 8:
            want = int.from_bytes(b"".join(chunks)[:8], "little")
    return b"".join(chunks)[8:]


# ------------------------------------------------------------------ which pages a call writes

def writable_ranges() -> list[tuple[int, int]]:
    """(start, end) addresses of this process's private writable mappings, sorted; [] when /proc cannot say."""
    out = []
    try:
        with open("/proc/self/maps", encoding="ascii", errors="replace") as f:
            for line in f:
                parts = line.split()
                if len(parts) >= 2 and parts[1].startswith("rw") and parts[1][3] == "p":
                    low, high = (int(x, 16) for x in parts[0].split("-"))
                    out.append((low, high))
    except OSError:
        return []
    return sorted(out)


def copied_pages() -> set[int]:
    """The addresses of the writable pages this process holds its own copy of (none shared with its parent)."""
    import numpy as np

    found: set[int] = set()
    try:
        with open("/proc/self/pagemap", "rb", buffering=0) as f:
            for low, high in writable_ranges():
                f.seek(low // PAGE * 8)
                entries = np.frombuffer(f.read((high - low) // PAGE * 8), dtype="<u8")
                mine = np.nonzero((entries & np.uint64(_PRESENT | _EXCLUSIVE)) == np.uint64(_PRESENT | _EXCLUSIVE))[0]
                found.update((low + int(i) * PAGE) for i in mine)
    except (OSError, ValueError):
        return set()
    return found


def learn(trials: Iterable[Callable[[], object]]) -> tuple[tuple[int, int], ...]:
    """(start, page count) runs of the pages a child of this process copies while it runs each trial (the union).

    Empty when /proc/self/pagemap does not tell (not Linux, or no exclusive-mapping flag): spares then
    only save the fork."""
    pages: set[int] = set()
    for trial in trials:
        pages |= _learn_one(trial)
    ranges = writable_ranges()
    starts = [low for low, _ in ranges]
    kept = sorted(p for p in pages if _inside(ranges, starts, p, p + PAGE))
    runs: list[tuple[int, int]] = []
    for page in kept:
        if runs and runs[-1][0] + runs[-1][1] * PAGE == page:
            runs[-1] = (runs[-1][0], runs[-1][1] + 1)
        else:
            runs.append((page, 1))
    return tuple(runs)


def _learn_one(trial: Callable[[], object]) -> set[int]:
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:
        code = 0
        try:
            close_all_but(write_fd)
            before = copied_pages()
            trial()
            with os.fdopen(write_fd, "wb") as out:
                out.write(pickle.dumps(sorted(copied_pages() - before)))
        except BaseException:  # noqa: BLE001 - a failed trial teaches nothing
            code = 1
        os._exit(code)
    os.close(write_fd)
    with os.fdopen(read_fd, "rb") as f:
        data = f.read()
    os.waitpid(pid, 0)
    return set(pickle.loads(data)) if data else set()


def _inside(ranges: list[tuple[int, int]], starts: list[int], low: int, high: int) -> bool:
    at = bisect.bisect_right(starts, low) - 1
    return at >= 0 and ranges[at][0] <= low and high <= ranges[at][1]


def write_pages(runs: tuple[tuple[int, int], ...]) -> bool:
    """Take each run's write (copy-on-write) faults now, where the pages are still writable; False when the kernel cannot.

    madvise(MADV_POPULATE_WRITE) faults the pages in as a write would, without reading or writing
    a byte, so it is safe on any page, a live thread stack's too. A kernel older than Linux 5.14
    refuses it: the spare then saves the call only the fork."""
    import ctypes

    madvise = ctypes.CDLL(None, use_errno=True).madvise
    madvise.argtypes, madvise.restype = (ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int), ctypes.c_int
    ranges = writable_ranges()
    starts = [low for low, _ in ranges]
    for start, count in runs:
        if _inside(ranges, starts, start, start + count * PAGE) and madvise(start, count * PAGE, _POPULATE_WRITE):
            if ctypes.get_errno() == errno.EINVAL:
                return False
    return True
