"""Status codes returned by the kernels (0 = ok) and what they tell the user to do."""

OK = 0
NONFINITE = 1
RUNAWAY = 2
SWITCH_LIMIT = 3
EXCEPTION = 9

MESSAGES = {
    OK: "ok",
    NONFINITE: "state or tangent vector became non-finite (NaN/inf); try more steps_per_period",
    RUNAWAY: "state exceeded the runaway limit (unbounded response); check damping and forcing",
    SWITCH_LIMIT: "too many switching crossings within one step (chattering or grazing); "
    "try more steps_per_period or raise solver.max_switches_per_step",
    EXCEPTION: "the worker raised an exception (message recorded in the store)",
}
