"""``run:``: how the points are spread over workers. Does not change any result."""

from __future__ import annotations

from gearsweep.config._checks import Choice, Int, Optional, Str
from gearsweep.config._schema import key, section

BACKENDS = ("loky", "dask")
START_METHODS = ("auto", "fork", "spawn")


@section
class Run:
    """Parallel execution."""

    jobs: int | None = key(
        None, Optional(Int(1, limit=4096)), "worker processes; `null`: all cores"
    )
    backend: str = key("loky", Choice(BACKENDS), "local processes (`loky`) or a `dask` cluster")
    start_method: str = key(
        "auto",
        Choice(START_METHODS),
        "how local (`loky`) workers start: `fork` copies the run process with its kernels "
        "loaded (no start-up; Linux), `spawn` starts fresh interpreters (joblib's loky "
        "executor); `auto`: `fork` where the platform has it",
    )
    scheduler: str | None = key(
        None, Optional(Str()), "address of a running dask scheduler (`dask` only)"
    )
    batch_size: int | None = key(
        None, Optional(Int(1, limit=1_000_000)), "points per task; `null`: chosen automatically"
    )
