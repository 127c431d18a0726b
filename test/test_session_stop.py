"""session_runner._stop: a session aborted at start stops its nodes without tracebacks."""
import signal
import subprocess
import sys

from racket_impact_ros.session_runner import _stop

#: a process still in its imports: Python code running at module level, no handlers yet
STARTING = 'import sys, time; print("importing", flush=True); time.sleep(30)'


def _default_signals() -> None:
    """SIGINT and SIGQUIT at their default action in the child: a shell without job control starts
    its background commands with both ignored (``make test &``), and an ignored SIGINT at start
    keeps Python from installing its KeyboardInterrupt handler, which is what this test is about."""
    for signum in (signal.SIGINT, signal.SIGQUIT):
        signal.signal(signum, signal.SIG_DFL)


def _starting_process() -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, '-c', STARTING], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=_default_signals)
    assert proc.stdout.readline().strip() == 'importing'
    return proc


def test_sigterm_ends_a_starting_node_silently_where_sigint_prints_a_traceback():
    interrupted, terminated = _starting_process(), _starting_process()
    codes = _stop({'a': interrupted}) | _stop({'b': terminated}, signal.SIGTERM)
    assert codes == {'a': -signal.SIGINT, 'b': -signal.SIGTERM}   # both ended by the signal
    assert 'KeyboardInterrupt' in interrupted.stderr.read()
    assert terminated.stderr.read() == ''
