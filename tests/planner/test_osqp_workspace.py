"""OSQP solves that depend on their data alone, whatever Ctrl-C does meanwhile.

OSQP installs its own SIGINT handler while it solves, also in a process that ignores SIGINT
(a sweep's Dask workers), and a SIGINT then ends the solve as ``interrupted``: a Ctrl-C in a
sweep turned one baseline cycle into a fallback plan. These tests send real SIGINTs to this
process while the baseline's QP solves, with SIGINT ignored and with a Python handler.
"""

import os
import signal
import threading
import time

import numpy as np
import pytest

from planner.baseline.config import PiecewiseJerkConfig
from planner.baseline.piecewise_jerk import JerkProblem, PiecewiseJerkSolver

N = 481  # the baseline's QP at 110 km/h: 240 m at 0.5 m


def _problems(count):
    """Lane changes to the left lane starting at different stations (a solve takes about
    1 ms, the time the signals below land in)."""
    out = []
    for k in range(count):
        reference = np.where(np.arange(N) >= 40 + 10 * k, 3.5, 0.0)
        out.append(JerkProblem(lower=np.full(N, -0.6), upper=np.full(N, 4.1),
                               reference=reference, end_l=3.5, initial=(0.0, 0.01 * k, 0.0),
                               dl_bound=2.0, ddl_bound=0.17, jerk_bound=0.0072))
    return out


def _solve_all(problems, repeats):
    solver = PiecewiseJerkSolver(PiecewiseJerkConfig())
    return [solver.solve(p) for _ in range(repeats) for p in problems]


def _assert_same(got, want):
    assert [s.status for s in got] == [s.status for s in want]
    for a, b in zip(got, want, strict=True):
        assert a.solved and np.array_equal(a.l, b.l) and np.array_equal(a.ddl, b.ddl)


@pytest.fixture
def sigint_disposition():
    """Restores this process's SIGINT handler after the test."""
    previous = signal.getsignal(signal.SIGINT)
    yield
    signal.signal(signal.SIGINT, previous)


def _solve_under(sender, problems, repeats):
    """``_solve_all`` while the thread ``sender(done)`` sends SIGINTs to this process."""
    done = threading.Event()
    thread = threading.Thread(target=sender, args=(done,))
    thread.start()
    try:
        return _solve_all(problems, repeats)
    finally:
        done.set()
        thread.join()


def test_sigint_ignored_by_the_process_leaves_every_solve_as_without(sigint_disposition):
    problems = _problems(8)
    want = _solve_all(problems, 4)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # as the sweep's workers

    def sender(done):
        while not done.is_set():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.002)

    _assert_same(_solve_under(sender, problems, 4), want)


def test_a_process_handler_sees_the_sigints_and_no_solve_changes(sigint_disposition):
    problems = _problems(8)
    want = _solve_all(problems, 6)
    received = []
    signal.signal(signal.SIGINT, lambda signum, frame: received.append(signum))

    def sender(done):
        while not done.is_set():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.003)

    _assert_same(_solve_under(sender, problems, 6), want)
    # (how many arrive depends on the timing: pending signals coalesce, and OSQP swallows
    # one that lands while it polishes; without the hand-back nearly all were swallowed)
    assert received
