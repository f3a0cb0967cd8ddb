"""A function and a list of items in; fn(item) for each item out, in item order, computed by a pool of forked worker processes.

The gallery build hands the changed entries here (build.py): each worker
compiles entries with its own Workshop (copied, still empty, at the fork,
so each loads an avatar or a library once) and sends back the files to
write as bytes; the parent writes them in entry order, so the site is
byte-identical whatever the number of workers. Items and the function reach
the workers through the fork itself (only an index is sent), so neither
needs to pickle; where there is no fork (Windows, macOS' default) the map
runs in this process.

A worker that dies (a segfault, os._exit, the OOM killer) breaks the whole
pool; the item it was on is then found by running the unfinished items one
at a time in a one-worker pool, only that one is given to `crashed`, and
the rest go on in a fresh pool.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence

# (fn, items) of the map in progress: set before the workers fork, read by them.
_TASK: tuple[Callable, Sequence] | None = None


def default_jobs() -> int:
    """The cores this process may run on (its affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def can_fork() -> bool:
    return "fork" in multiprocessing.get_all_start_methods()


def ordered_map(fn: Callable, items: Sequence, jobs: int,
                crashed: Callable[[object, BaseException], object]) -> Iterator:
    """fn(item) for each item, in order; `crashed(item, error)` stands in for an item whose worker died.

    jobs <= 1, a single item or no fork: every fn(item) runs here, in order. The first
    pool starts now (before the caller starts any thread, e.g. a progress bar)."""
    if jobs <= 1 or len(items) <= 1 or not can_fork():
        return (fn(item) for item in items)
    global _TASK
    _TASK = (fn, items)
    first = _Pool(min(jobs, len(items)), range(len(items)))
    return _ordered(first, items, jobs, crashed)


def _ordered(pool: _Pool, items: Sequence, jobs: int, crashed) -> Iterator:
    global _TASK
    try:
        start = 0
        while start < len(items):
            for index, result, error in pool.results():
                if result is _BROKEN:
                    break
                yield crashed(items[index], error) if error is not None else result
                start = index + 1
            else:
                return
            # The pool broke on an item at or after `start`: run that one alone, then the rest anew.
            [(_, result, error)] = list(_Pool(1, [start]).results())
            yield crashed(items[start], error) if error is not None else result
            start += 1
            if start < len(items):
                pool = _Pool(min(jobs, len(items) - start), range(start, len(items)))
    finally:
        _TASK = None


_BROKEN = object()  # results() marker: the pool died before this item's result came back


class _Pool:
    """One process pool running fn over some item indexes."""

    def __init__(self, workers: int, indexes) -> None:
        from concurrent.futures import ProcessPoolExecutor

        from concurrent.futures.process import BrokenProcessPool

        self.executor = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork"))
        self.alone = len(indexes) == 1  # a break is then this item's own doing
        self.futures = []
        for i in indexes:
            try:
                self.futures.append((i, self.executor.submit(_run, i)))
            except BrokenProcessPool as exc:  # a worker died already: results() stops at item i
                self.futures.append((i, _Failed(exc)))
                break

    def results(self) -> Iterator[tuple[int, object, BaseException | None]]:
        """(index, fn's result, None) in order; (index, None, error) for an item whose fn raised;
        (index, _BROKEN, error) and the end when the pool broke, unless it was the pool's only item."""
        from concurrent.futures.process import BrokenProcessPool

        try:
            for index, future in self.futures:
                try:
                    yield index, future.result(), None
                except BrokenProcessPool as exc:
                    if self.alone:
                        yield index, None, exc
                    else:
                        yield index, _BROKEN, exc
                    return
                except Exception as exc:  # noqa: BLE001 - fn's own failure costs its item only
                    yield index, None, exc
        finally:
            self.executor.shutdown(wait=True, cancel_futures=True)


class _Failed:
    """Stands in for the future of an item the broken pool would not take."""

    def __init__(self, error: BaseException) -> None:
        self.error = error

    def result(self):
        raise self.error


def _run(index: int):
    fn, items = _TASK
    return fn(items[index])
