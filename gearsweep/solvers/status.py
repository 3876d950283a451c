"""Status codes of a computed point (0 = ok) and what they tell the user to do.

Codes 1–4 come from the kernels; the others from the Python side of a run.
"""

OK = 0
NONFINITE = 1
RUNAWAY = 2
SWITCH_LIMIT = 3
SLIDING = 4
WORKER_LOST = 8
EXCEPTION = 9
OUT_OF_RANGE = 10

#: statuses that are results rather than failures: the state grew past the runaway limit, an
#: unbounded response of the model (motion class "diverged"); every other non-zero status
#: is a failed point (exit code 1 of `run`)
RESULT_STATUSES = (OK, RUNAWAY)


def is_failure(status):
    """True (elementwise for arrays) where ``status`` is a failure, not a result."""
    import numpy as np

    status = np.asarray(status)
    out = (status != OK) & (status != RUNAWAY)
    return bool(out) if out.ndim == 0 else out


MESSAGES = {
    OK: "ok",
    NONFINITE: "state or tangent vector became non-finite (NaN/inf); try more steps_per_period",
    RUNAWAY: "state exceeded the runaway limit (unbounded response); check damping and forcing",
    SWITCH_LIMIT: "too many switching crossings within one step (chattering or grazing); "
    "try more steps_per_period or raise solver.max_switches_per_step",
    SLIDING: "sliding motion on two jump surfaces at once (Filippov sliding of codimension 2, "
    "which this engine does not integrate); the point is stopped there",
    WORKER_LOST: "the worker process computing this point died each time it was tried (killed, "
    "out of memory or crashed); rerun with fewer --jobs or look at the system log",
    EXCEPTION: "the worker raised an exception (message recorded in the store)",
    OUT_OF_RANGE: "the drawn value lies outside the parameter's valid range (e.g. a negative "
    "backlash from a wide normal): it describes no gear pair and is not integrated; use "
    "distribution: truncated_normal or a smaller variance",
}


def sliding_message(surface: str, tau: float) -> str:
    """The message of a SLIDING stop, with the surface and the time."""
    return (
        f"sliding motion on surface {surface} at τ = {tau:.6g} while sliding on another jump "
        "surface (Filippov sliding of codimension 2, which this engine does not integrate); the "
        "point is stopped there"
    )
