"""The command's fast exit (gearsweep.__main__._leave): the exit status, everything written to
the standard streams and the exit handlers survive skipping the interpreter's teardown, and
with another thread alive the normal exit runs instead (it joins the thread)."""

from __future__ import annotations

import subprocess
import sys
import textwrap


def _python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=60
    )


def test_status_streams_and_exit_handlers_survive():
    out = _python("""\
        import atexit, sys
        from gearsweep.__main__ import _leave
        atexit.register(lambda: print("handler ran"))
        sys.stdout.write("x" * 200000)
        sys.stderr.write("to stderr")
        _leave(3)
        print("not reached")
        """)
    assert out.returncode == 3
    assert out.stdout == "x" * 200000 + "handler ran\n"
    assert out.stderr == "to stderr"


def test_codes_as_sys_exit_gives_them():
    assert _python("from gearsweep.__main__ import _leave; _leave(None)").returncode == 0
    message = _python("from gearsweep.__main__ import _leave; _leave('no such file')")
    assert message.returncode == 1
    assert message.stderr == "no such file\n"


def test_another_thread_alive_takes_the_normal_exit():
    out = _python("""\
        import threading, time
        from gearsweep.__main__ import _leave
        def late():
            time.sleep(0.3)
            print("thread finished", flush=True)
        threading.Thread(target=late).start()
        _leave(5)
        """)
    assert out.returncode == 5
    assert out.stdout == "thread finished\n"  # joined, not cut off


def test_command_exit_statuses(tmp_path):
    gearsweep = [sys.executable, "-m", "gearsweep"]
    bad = tmp_path / "bad.yaml"
    bad.write_text("study: x\nmodel: {name: no_such_model}\n")
    run = subprocess.run([*gearsweep, "validate", str(bad)], capture_output=True, text=True)
    assert run.returncode == 2
    assert "no_such_model" in run.stderr
    listed = subprocess.run([*gearsweep, "models"], capture_output=True, text=True)
    assert listed.returncode == 0
    assert "sbg_mesh" in listed.stdout
