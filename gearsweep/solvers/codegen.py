"""One compiled kernel module per model, cached on disk by numba.

Why generate source: numba's cache does not work for a kernel that receives the model's
functions as arguments (a cache miss and a new cache file in every process), nor for a jitted
wrapper that closes over them ("uses dynamic globals"). A kernel that calls the model's
functions as *module globals* caches fine. So for each model we write a copy of the
engine template :mod:`gearsweep.solvers.rk4_switching` whose model block imports the model's
functions and sets its sizes (DIM, N_EXCITATION, N_SWITCH, N_OBSERVABLES) and surface kinds as
compile-time constants, from the :class:`~gearsweep.models.base.Model` (the one place a model
declares them), into a kernel directory, and import it from there. The file is
only rewritten when its text changes, so numba's cache (keyed on the file's path and
modification time) stays valid and a second run, and every worker process, loads machine code
instead of compiling.

The kernel directory is ``$GEARSWEEP_KERNEL_DIR`` if set, else ``gearsweep/_kernels`` inside the
installed package when writable, else ``~/.cache/gearsweep/kernels``.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import importlib.util
import inspect
import os
import py_compile
import re
import sys
import tempfile
from pathlib import Path
from types import ModuleType

from gearsweep.models import Model, get_model

_TEMPLATE = Path(__file__).with_name("rk4_switching.py")
_BLOCK_START = "# >>> model: this block is replaced by gearsweep.solvers.codegen\n"
_BLOCK_END = "# <<< model\n"
_TANGENT_LINE = "N_TANGENT = 1  # substituted by gearsweep.solvers.codegen"
_LANES_LINE = "LANES = 16  # substituted by gearsweep.solvers.codegen"
_SUBSTEP_LINE = "SUBSTEP_CALLS = False  # substituted by gearsweep.solvers.codegen"
_STUB = "gearsweep.solvers._model_stub"
#: functions every model module defines, and those it may leave out
REQUIRED_FUNCTIONS = ("excitation", "rhs", "observables")
OPTIONAL_FUNCTIONS = ("switching", "jacobian", "switching_gradient", "reset", "reset_jacobian")
_KIND_CODES = {"kink": 0, "jump": 1, "reset": 2}
_loaded: dict[str, ModuleType] = {}


def kernel_dir() -> Path:
    env = os.environ.get("GEARSWEEP_KERNEL_DIR")
    if env:
        return Path(env)
    inside = Path(__file__).resolve().parent.parent / "_kernels"
    try:
        inside.mkdir(exist_ok=True)
        if os.access(inside, os.W_OK):
            return inside
    except OSError:
        pass
    return Path.home() / ".cache" / "gearsweep" / "kernels"


def model_block(model: Model) -> str:
    """The text that replaces the template's model block for ``model``: imports of its
    functions (placeholders for the optional ones it leaves out) and its sizes and surface
    kinds as compile-time constants."""
    module = importlib.import_module(model.module)
    have = [
        f for f in REQUIRED_FUNCTIONS + OPTIONAL_FUNCTIONS if callable(getattr(module, f, None))
    ]
    stub = [f for f in OPTIONAL_FUNCTIONS if f not in have and f != "switching"]
    lines = [f"from {model.module} import (  # noqa: F401"]
    lines += [f"    {f}," for f in sorted(have)]
    lines.append(")")
    if stub or "switching" not in have:
        lines.append(f"from {_STUB} import (  # noqa: F401")
        lines += [f"    {f}," for f in sorted(stub)]
        if "switching" not in have:
            lines.append("    no_switching as switching,")
        lines.append(")")
    kinds = [_KIND_CODES[k] for k in model.switch_kind_list()]
    lines += [
        "",
        f"DIM = {int(model.dim)}",
        f"N_EXCITATION = {int(model.n_excitation)}",
        f"N_SWITCH = {int(model.n_switch)}",
        f"N_OBSERVABLES = {len(model.observables)}",
        f"SWITCH_KIND = {tuple(kinds) if kinds else (0,)!r}",
        f"ANY_EVENT_MAP = {any(k != 0 for k in kinds)}",
        f"HAS_JUMP = {any(k == 1 for k in kinds)}",
        f"HAS_JACOBIAN = {'jacobian' in have}",
        f"HAS_GRADIENT = {'switching_gradient' in have}",
        f"HAS_RESET_JACOBIAN = {'reset_jacobian' in have}",
    ]
    return "\n".join(lines) + "\n"


def model_source_digest(model: Model) -> str:
    """sha1 of the model module's source file: part of the kernel's text, so that editing a
    model (built-in or plug-in) writes a new kernel file and numba compiles it afresh (numba's
    cache only looks at the kernel file itself)."""
    module = importlib.import_module(model.module)
    try:
        data = Path(inspect.getsourcefile(module) or "").read_bytes()
    except (OSError, TypeError):
        data = model.module.encode()
    return hashlib.sha1(data).hexdigest()


def kernel_source(model: Model, n_tangent: int = 1) -> str:
    """Engine template text with the model block, the number of tangent vectors, the
    ensemble kernel's lane count and the sub-steps' trial (inlined or called) substituted."""
    text = _TEMPLATE.read_text()
    lines = (_BLOCK_START, _BLOCK_END, _TANGENT_LINE, _LANES_LINE, _SUBSTEP_LINE)
    if any(line not in text for line in lines):
        raise RuntimeError(f"{_TEMPLATE}: substitution lines not found")  # pragma: no cover
    head, rest = text.split(_BLOCK_START, 1)
    _, tail = rest.split(_BLOCK_END, 1)
    text = head + model_block(model) + tail
    text = text.replace(_TANGENT_LINE, f"N_TANGENT = {int(n_tangent)}", 1)
    text = text.replace(_LANES_LINE, f"LANES = {int(model.lanes())}", 1)
    text = text.replace(_SUBSTEP_LINE, f"SUBSTEP_CALLS = {bool(model.substep_calls)}", 1)
    header = (
        f"# Generated by gearsweep.solvers.codegen from {_TEMPLATE.name} for {model.module}.\n"
        f"# Model source sha1 {model_source_digest(model)}.\n"
        "# Do not edit: regenerated whenever the template or the model changes.\n"
    )
    return header + text


def kernel_key(model: Model) -> str:
    """File-name-safe key of a model's kernels (its module path)."""
    return re.sub(r"[^A-Za-z0-9_]", "_", model.module)


def kernel_module(model: Model | str, n_tangent: int = 1) -> ModuleType:
    """The compiled kernel module for ``model`` (a Model, or a name :func:`get_model` takes)
    with ``n_tangent`` tangent vectors (imported once per process; a kernel per value, since
    the loops over the tangent vectors unroll only when their number is a compile-time
    constant; per ensemble width, ``model.lanes()``; and per ``model.substep_calls``)."""
    if isinstance(model, str):
        model = get_model(model)
    key = _variant_key(model, n_tangent)
    if key in _loaded:
        return _loaded[key]
    path, source = _kernel_file(model, n_tangent)
    directory = path.parent
    directory.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text() != source:
        # write atomically: workers may import the file while the parent writes it
        fd, tmp = tempfile.mkstemp(dir=directory, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            fh.write(source)
        os.replace(tmp, path)
        _remove_stale(directory, key, path)
    _write_bytecode(path)
    name = f"gearsweep._kernels.{path.stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _loaded[key] = module
    return module


def _variant_key(model: Model, n_tangent: int) -> str:
    called = "_c" if model.substep_calls else ""
    return f"{kernel_key(model)}_k{int(n_tangent)}_l{int(model.lanes())}{called}"


def _kernel_file(model: Model, n_tangent: int) -> tuple[Path, str]:
    """The path :func:`kernel_module` keeps the kernel file at (it may not exist yet) and the
    text it holds."""
    source = kernel_source(model, n_tangent)
    digest = hashlib.sha1(source.encode()).hexdigest()[:10]
    return kernel_dir() / f"kernel_{_variant_key(model, n_tangent)}_{digest}.py", source


def kernels_cached(model: Model, n_tangent: int, ensemble: bool) -> bool:
    """Whether numba's cache holds an entry for the entry points a run calls (the one-point
    kernel, and the ensemble kernel if ``ensemble``) of ``model`` with ``n_tangent`` tangent
    vectors, written after the kernel file: an index file of each, newer than the file. Only
    a hint (an entry may be for another CPU or signature, and NUMBA_CACHE_DIR moves the cache
    elsewhere: False)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return False
    path, _ = _kernel_file(model, n_tangent)
    names = ("integrate_point", "integrate_ensemble") if ensemble else ("integrate_point",)
    try:
        written = path.stat().st_mtime
        cache = path.parent / "__pycache__"
        return all(
            any(index.stat().st_mtime >= written for index in cache.glob(f"{path.stem}.{f}-*.nbi"))
            for f in names
        )
    except OSError:
        return False


@contextlib.contextmanager
def compile_lock(model: Model | str, n_tangent: int = 1, ensemble: bool = False):
    """Hold this model's kernels on this host while the block compiles them: processes that
    start at once (spawned workers beside the run process, the Dask workers of one host)
    compile each kernel once; the others wait, then load it from numba's cache. Where the
    cache holds the kernels already (:func:`kernels_cached`) the block runs unlocked, so that
    loads stay side by side.

    An exclusive ``flock`` on ``.lock_<key>`` in the kernel directory, released when the block
    ends or its process dies. Where none can be taken (no fcntl, a directory that cannot be
    written, a file system without flock) the block runs unlocked, as before: numba writes its
    cache files atomically, so side-by-side compiles cost time and memory, not correctness."""
    if isinstance(model, str):
        model = get_model(model)
    if kernels_cached(model, n_tangent, ensemble):
        yield
        return
    try:
        import fcntl

        directory = kernel_dir()
        directory.mkdir(parents=True, exist_ok=True)
        handle = open(directory / f".lock_{kernel_key(model)}", "a")  # noqa: SIM115
    except (ImportError, OSError):
        handle = None  # the block runs outside the except clause: no context for its errors
    if handle is None:
        yield
        return
    with handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX)
        except OSError:
            pass  # no locks on this file system
        yield


def _write_bytecode(path: Path) -> None:
    """Write the kernel file's .pyc if it is missing or stale, even where
    PYTHONDONTWRITEBYTECODE is set: the import would otherwise compile the 1 800-line file from
    source in every process (18 ms of each start-up). A directory that cannot be written just
    leaves the import to compile it."""
    cached = Path(importlib.util.cache_from_source(str(path)))
    try:
        if cached.exists() and cached.stat().st_mtime >= path.stat().st_mtime:
            return
        py_compile.compile(str(path), cfile=str(cached), doraise=True)
    except (OSError, py_compile.PyCompileError):
        pass


def _remove_stale(directory: Path, key: str, current: Path) -> None:
    """Delete older generated files of this kernel and their numba cache files."""
    own = re.compile(rf"kernel_{re.escape(key)}_[0-9a-f]{{10}}")  # not a longer key's files
    for stale in directory.glob(f"kernel_{key}_*.py"):
        if stale != current and own.fullmatch(stale.stem):
            stale.unlink(missing_ok=True)
            for cached in (directory / "__pycache__").glob(f"{stale.stem}.*"):
                cached.unlink(missing_ok=True)
