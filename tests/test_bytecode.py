"""Generated kernel files get their .pyc even where PYTHONDONTWRITEBYTECODE is set
(gearsweep.solvers.codegen._write_bytecode): an import in a new process then reads the bytecode
instead of compiling the 1 800-line file from source; a stale .pyc is rewritten; a directory
that cannot be written is no error."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import textwrap
from pathlib import Path

from gearsweep.solvers.codegen import _write_bytecode

# imports `path` as a module in a process that may not write bytecode, and prints how many
# modules the import system compiled from source on the way
PROBE = textwrap.dedent("""\
    import importlib.util, sys
    import importlib._bootstrap_external as be
    compiled = []
    original = be.SourceLoader.source_to_code
    def counting(self, data, path, *args, **kwargs):
        compiled.append(path)
        return original(self, data, path, *args, **kwargs)
    be.SourceLoader.source_to_code = counting
    spec = importlib.util.spec_from_file_location("probe_module", sys.argv[1])
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    print(len(compiled), module.VALUE)
    """)


def _import_in_new_process(path: Path) -> tuple[int, str]:
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    out = subprocess.run(
        [sys.executable, "-c", PROBE, str(path)], capture_output=True, text=True, env=env
    )
    assert out.returncode == 0, out.stderr[-2000:]
    n, value = out.stdout.split()
    return int(n), value


def test_bytecode_written_and_used_without_bytecode_writing(tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "dont_write_bytecode", True)
    src = tmp_path / "mod.py"
    src.write_text("VALUE = 1\n")
    assert _import_in_new_process(src) == (1, "1")  # no .pyc: compiled from source
    assert not Path(importlib.util.cache_from_source(str(src))).exists()  # and none written

    _write_bytecode(src)
    assert Path(importlib.util.cache_from_source(str(src))).exists()
    assert _import_in_new_process(src) == (0, "1")  # read from the bytecode

    src.write_text("VALUE = 2\n")
    later = src.stat().st_mtime + 5.0
    os.utime(src, (later, later))  # edited after its .pyc was written: stale
    _write_bytecode(src)
    assert _import_in_new_process(src) == (0, "2")  # rewritten, and the new value


def test_unwritable_bytecode_directory_is_no_error(tmp_path):
    src = tmp_path / "mod.py"
    src.write_text("VALUE = 3\n")
    (tmp_path / "__pycache__").write_text("a file where the directory would go")
    _write_bytecode(src)  # nothing raised
    assert _import_in_new_process(src) == (1, "3")  # the import compiles it, as before


def test_kernel_module_leaves_its_bytecode(tmp_path):
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "GEARSWEEP_KERNEL_DIR": str(tmp_path)}
    load = (
        "import sys; from gearsweep.solvers.codegen import kernel_module; "
        "print(kernel_module('sbg_mesh', 1).__file__)"
    )
    out = subprocess.run([sys.executable, "-c", load], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    path = Path(out.stdout.split()[-1])
    assert path.parent == tmp_path
    cached = Path(importlib.util.cache_from_source(str(path)))
    assert cached.exists()  # written although the process could not write bytecode
    assert cached.stat().st_mtime >= path.stat().st_mtime
