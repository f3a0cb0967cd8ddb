"""The spares (author/spares.py): one call per pre-forked child, budgets from the call, isolation, dead spares skipped, pages learnt and pre-faulted."""

from __future__ import annotations

import array
import gc
import os
import resource
import signal
import sys
import threading
from pathlib import Path

import pytest

from step2vrml.author import spares as spares_module, worker
from step2vrml.author.spares import PAGE, Spares, copied_pages, learn, write_pages
from step2vrml.author.worker import Budget
from step2vrml.diagnostics import StepError, fail
from forkkit import in_child

SEEN: list[int] = []  # what a call leaves behind in its child; the next call must not see it


def leave_a_mark(value: int) -> list[int]:
    SEEN.append(value)
    return list(SEEN)


def spin() -> None:
    while True:
        pass


def hog() -> int:
    return len(bytearray(1 << 31))


def idle() -> None:
    threading.Event().wait()  # forever, using no CPU: only the wall-clock deadline stops it


def refuse() -> None:
    raise fail("no, thanks")


def wait_for(path: str) -> int:
    """In a child: block until the test opens the Gate at `path` (a FIFO: no polling), then its pid."""
    with open(path, "rb", buffering=0) as fifo:  # the open blocks until the gate has a writer
        fifo.read(1)
    return os.getpid()


class Gate:
    """A FIFO that calls running `wait_for` block on until the test lets `n` of them through."""

    def __init__(self, path: Path) -> None:
        os.mkfifo(path)
        self.path, self._fd = str(path), None

    def open(self, n: int) -> None:
        if self._fd is None:  # held open until close: bytes wait in the FIFO for readers still to come
            self._fd = os.open(self.path, os.O_RDWR)
        os.write(self._fd, b"+" * n)

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)


def wait_dead(pid: int) -> None:
    """Block until the child `pid` of this process has exited (left for its parent's reaper to collect)."""
    try:
        os.waitid(os.P_PID, pid, os.WEXITED | os.WNOWAIT)
    except ChildProcessError:  # already collected: it is gone
        pass


@pytest.fixture
def pool():
    pool = Spares(2)
    yield pool
    pool.close()


def full(pool: Spares) -> Spares:
    """The pool once its filler has replaced every spare taken."""
    pool.wait_full()
    return pool


def test_each_call_starts_from_the_state_the_spare_was_forked_with(pool):
    answers = [full(pool).run(leave_a_mark, i) for i in range(5)]  # the two spares, then their replacements
    assert answers == [[i] for i in range(5)]
    assert SEEN == [] and pool.calls == 5 and pool.forked_on_demand == 0 and len(full(pool).pids()) == 2


def test_a_calls_error_comes_back_as_its_diagnostics(pool):
    with pytest.raises(StepError, match="no, thanks"):
        pool.run(refuse)
    assert pool.run(leave_a_mark, 7) == [7]


def test_a_cpu_runaway_is_stopped_at_its_budget_and_the_next_call_is_answered(pool):
    with pytest.raises(StepError, match="was stopped"):
        pool.run(spin, budget=Budget(cpu_s=1))
    assert pool.run(leave_a_mark, 1) == [1]


def test_a_call_over_its_memory_budget_is_stopped(pool):
    with pytest.raises(StepError, match="more than 64 MiB of memory|memory budget"):
        pool.run(hog, budget=Budget(cpu_s=5, memory_bytes=64 << 20))
    assert pool.run(leave_a_mark, 2) == [2]


def test_a_call_that_only_waits_is_killed_at_the_wall_clock_deadline(pool, monkeypatch):
    monkeypatch.setattr(worker, "WALL_FACTOR", 0.25)
    monkeypatch.setattr(spares_module, "WALL_FACTOR", 0.25)
    with pytest.raises(StepError, match="took more than 0.25 s"):
        pool.run(idle, budget=Budget(cpu_s=1))
    assert pool.run(leave_a_mark, 3) == [3]


def cpu_limit() -> int:
    return resource.getrlimit(resource.RLIMIT_CPU)[0]


def test_the_cpu_budget_counts_from_the_call_not_from_the_spares_preparation(pool):
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # a process that has had 5 s of CPU gets 3 more, not 3 in all
        worker.limit(Budget(cpu_s=3), 5)
        os.write(write, bytes(resource.getrlimit(resource.RLIMIT_CPU)))
        os._exit(0)
    os.close(write)
    answer = os.read(read, 2)
    os.waitpid(pid, 0)
    os.close(read)
    assert answer == bytes([8, 9])
    assert pool.run(cpu_limit, budget=Budget(cpu_s=3)) >= 3


@pytest.mark.parametrize("wait", [True, False])
def test_killed_spares_are_skipped_and_the_call_still_answered(pool, wait):
    for pid in pool.pids():
        os.kill(pid, signal.SIGKILL)
        if wait:  # dead for sure before the call (else the call may race its death: the receipt decides)
            wait_dead(pid)
    assert pool.run(leave_a_mark, 5) == [5]
    if wait:
        assert pool.forked_on_demand == 1  # both spares dead: the call forked its own child
    assert full(pool).run(leave_a_mark, 6) == [6]


def test_concurrent_calls_each_get_their_own_child(tmp_path):
    pool = Spares(1)
    go, results, errors = Gate(tmp_path / "go"), [], []

    def call() -> None:
        try:
            results.append(pool.run(wait_for, go.path))
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=call) for _ in range(3)]
    try:
        for thread in threads:
            thread.start()
        pool.wait_calls(3)
        go.open(3)
        for thread in threads:
            thread.join()  # each call ends by its own budget at the latest
        assert not errors and len(set(results)) == 3 and os.getpid() not in results
        assert pool.run(leave_a_mark, 8) == [8]
    finally:
        go.open(3)  # whatever failed, no call stays blocked
        pool.close()
        go.close()


class Unpicklable:
    def __init__(self) -> None:
        self.items: list[int] = []
        self.cannot_pickle = lambda: None


def append_to(box: Unpicklable, value: int) -> list[int]:
    box.items.append(value)
    return list(box.items)


def test_a_shared_object_goes_by_reference_and_its_changes_stay_in_the_call(pool):
    box = Unpicklable()
    old = pool.pids()
    pool.share(box)
    assert not set(old) & set(pool.pids())  # forked before the share: they lack the object, retired
    assert [pool.run(append_to, box, i) for i in range(3)] == [[0], [1], [2]]
    assert box.items == []
    with pytest.raises(Exception):
        pool.run(append_to, Unpicklable(), 1)  # not shared: it must pickle, and cannot


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc/self/pagemap")
def test_learn_finds_the_pages_a_trial_writes_and_a_spare_prefaults_them():
    pages = 32
    buffer = array.array("B", bytes(pages * PAGE))
    start = -(-buffer.buffer_info()[0] // PAGE) * PAGE  # the first whole page in it
    wanted = {start + i * PAGE for i in range(pages - 1)}

    def trial() -> None:
        for address in wanted:
            buffer[address - buffer.buffer_info()[0]] = 1

    runs = learn([trial])
    learnt = {s + i * PAGE for s, n in runs for i in range(n)}
    if not learnt:
        pytest.skip("this kernel's pagemap has no exclusive-mapping flag")
    assert wanted <= learnt

    def child() -> bytes:  # it copies the pages (or says the kernel cannot), and no byte changes
        before = bytes(buffer)
        done = write_pages(runs)
        return bytes([not done or wanted <= copied_pages(), bytes(buffer) == before])

    assert in_child(child, 2) == b"\x01\x01"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc/self/pagemap")
def test_a_spare_forked_while_a_call_computes_does_not_prefault(tmp_path):
    pages = 2048
    buffer = array.array("B", bytes(pages * PAGE))
    runs = learn([lambda: [buffer.__setitem__(i, 1) for i in range(0, pages * PAGE, PAGE)]])
    if sum(n for _, n in runs) < pages - 1:
        pytest.skip("this kernel's pagemap has no exclusive-mapping flag")
    gc.disable()  # a collection in a spare of this big test process would copy pages of its own
    pool = Spares(1, runs)
    go = Gate(tmp_path / "go")

    def next_call() -> tuple[bool, int]:
        """Whether the next call's child had pre-faulted, and the page faults its preparation took."""
        before = pool.prepared_faults, pool.prefaulted_calls
        assert full(pool).run(leave_a_mark, 0) == [0]
        return pool.prefaulted_calls - before[1] == 1, pool.prepared_faults - before[0]

    try:
        waiting = threading.Thread(target=pool.run, args=(wait_for, go.path))
        waiting.start()  # takes the pre-faulted spare and keeps computing
        pool.wait_calls(1)
        assert pool.run(leave_a_mark, 1) == [1]  # no spare left: forked for it; then a replacement, mid-call
        while_computing, _ = next_call()
        go.open(1)
        waiting.join()
        next_call()  # takes the spare forked while the waiting call computed
        when_idle, faults = next_call()
        # The decision is read from the pool; the faults say the pre-fault really wrote the pages (a
        # child's other faults, from the fork's aftermath in a big test process, vary with the process).
        assert not while_computing and when_idle and faults >= pages - 1, (while_computing, when_idle, faults)
    finally:
        go.open(1)
        pool.close()
        go.close()
        gc.enable()
