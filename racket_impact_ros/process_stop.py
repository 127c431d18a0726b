"""Stopping a process that serves calls over a multiprocessing pipe (the impact node's
pipeline child and that child's prediction helper). No ROS imports."""
from __future__ import annotations

from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from typing import Optional


def stop_over_pipe(conn: Optional[Connection], process: Optional[BaseProcess], timeout_s: float) -> None:
    """Ask the process at the other end of ``conn`` to stop (None on the pipe), close this
    end, wait up to ``timeout_s`` (s) for it to exit, then terminate it and wait as long
    again. Either may be None (nothing to do for it); a broken pipe is not an error."""
    if conn is not None:
        try:
            conn.send(None)
        except (OSError, ValueError):
            pass
        conn.close()
    if process is not None:
        process.join(timeout_s)
        if process.is_alive():
            process.terminate()
            process.join(timeout_s)
