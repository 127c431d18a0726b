"""Real-time scheduling for a node's process (Linux ``SCHED_FIFO``), ROS-free.

A lab PC runs more than the impact node: a viewer, a recorder, a compile. On
two cores, one busy loop beside the node was enough to push the event
latency's p99 from under 20 ms to 97 ms (README, performance): the fit waits
for a core under the fair scheduler. The usual remedy for a ROS 2 node with a
latency budget (ros2/realtime_support, the ROS 2 real-time guide) is a
real-time policy for its threads, which preempts every normal-policy task.

:func:`apply_realtime_priority` puts *every* thread of the calling process
(the executor's, the DDS middleware's, any other already started) under
``SCHED_FIFO`` at one priority. Threads and processes started afterwards
inherit the policy (``fork``/``exec`` keep it: the ``spawn`` children of
``pipeline_process`` and ``prediction_helper`` get it when started after the
call). The kernel's real-time throttling (``/proc/sys/kernel/sched_rt_runtime_us``,
950 ms per s by default) still leaves normal tasks a share if a real-time
thread ever spins.

It needs the right to: root, ``CAP_SYS_NICE``, or an ``rtprio`` limit at
least the priority (``/etc/security/limits.conf``: ``@realtime - rtprio 50``).
Without it nothing changes and the outcome says why; the caller decides how
loudly to report it.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Callable, List, Optional

#: Highest priority accepted (Linux SCHED_FIFO: 1-99).
MAX_PRIORITY = 99

POLICY_NAMES = {getattr(os, name): name for name in ('SCHED_OTHER', 'SCHED_BATCH', 'SCHED_IDLE', 'SCHED_FIFO',
                                                     'SCHED_RR') if hasattr(os, name)}


@dataclass(frozen=True)
class SchedulingOutcome:
    """What :func:`apply_realtime_priority` did."""

    requested: int          # priority asked for (0: none)
    applied: bool           # every thread of the process is now SCHED_FIFO at ``requested``
    threads: int            # threads whose policy was changed
    error: str = ''         # why not, when not applied

    def describe(self) -> str:
        """One line for a log or a diagnostics value."""
        if not self.requested:
            return 'normal scheduling (realtime_priority 0)'
        if self.applied:
            return f'SCHED_FIFO priority {self.requested} on {self.threads} threads'
        return (f'SCHED_FIFO priority {self.requested} not applied ({self.error}); it needs root, CAP_SYS_NICE '
                f'or an rtprio limit of at least {self.requested} (limits.conf)')


def process_thread_ids(pid: Optional[int] = None) -> List[int]:
    """Thread ids of a process (default: this one), from ``/proc/<pid>/task``."""
    task_dir = f'/proc/{pid if pid is not None else "self"}/task'
    return sorted(int(name) for name in os.listdir(task_dir))


def scheduling_of(tid: int) -> str:
    """A thread's or process's policy and priority, e.g. 'SCHED_FIFO 20' or 'SCHED_OTHER 0'."""
    policy = os.sched_getscheduler(tid)
    return f'{POLICY_NAMES.get(policy, str(policy))} {os.sched_getparam(tid).sched_priority}'


def restore_normal_scheduling() -> None:
    """Every thread of this process back to SCHED_OTHER (undoes :func:`apply_realtime_priority`)."""
    for tid in process_thread_ids():
        try:
            os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
        except ProcessLookupError:
            pass                # the thread ended meanwhile


def apply_realtime_priority(priority: int,
                            setter: Optional[Callable[[int, int, object], None]] = None) -> SchedulingOutcome:
    """Put every thread of this process under SCHED_FIFO at ``priority`` (1-99; 0 does nothing).

    ``setter`` is ``os.sched_setscheduler`` (replaceable in tests). The first
    thread that cannot be changed stops the call, and the threads already
    changed get their former policy back, so the process is never left half
    real-time.
    """
    priority = int(priority)
    if not 0 <= priority <= MAX_PRIORITY:
        raise ValueError(f'realtime priority {priority} outside 0-{MAX_PRIORITY}')
    if priority == 0:
        return SchedulingOutcome(0, False, 0)
    if not hasattr(os, 'SCHED_FIFO'):
        return SchedulingOutcome(priority, False, 0, 'SCHED_FIFO is not available on this platform')
    setter = setter or os.sched_setscheduler
    changed = []                # (thread id, its former policy, its former parameters)
    for tid in process_thread_ids():
        try:
            former = (tid, os.sched_getscheduler(tid), os.sched_getparam(tid))
            setter(tid, os.SCHED_FIFO, os.sched_param(priority))
        except ProcessLookupError:
            continue            # the thread ended meanwhile
        except OSError as exc:
            for done, policy, param in changed:
                setter(done, policy, param)
            return SchedulingOutcome(priority, False, 0, f'{type(exc).__name__}: {exc.strerror or exc}')
        changed.append(former)
    return SchedulingOutcome(priority, True, len(changed))
