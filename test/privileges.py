"""Whether this user may use real-time scheduling, and a command prefix that takes the right away
(for tests of both sides of ``racket_impact_ros.realtime``)."""
from __future__ import annotations

import os
import subprocess
import sys

#: Runs a command without the right to real-time scheduling: an rtprio limit of 0 and, for root, no
#: CAP_SYS_NICE (util-linux's prlimit and setpriv).
WITHOUT_RTPRIO = ['prlimit', '--rtprio=0'] + (
    ['setpriv', '--bounding-set', '-sys_nice', '--inh-caps', '-sys_nice'] if os.geteuid() == 0 else [])


def may_use_fifo() -> bool:
    """Whether this user may put a thread under SCHED_FIFO (tried in a short-lived child process)."""
    code = 'import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))'
    return subprocess.run([sys.executable, '-c', code], capture_output=True).returncode == 0
