"""The store layout, defined once, as data.

Every dataset of a store is one :class:`DatasetSpec`: its path inside its group, dtype,
dimension names (sizes come from the study), units (literal, or a ``{placeholder}`` filled
from the model: parameter, observable, state and time units), description, and the attribute
of a record in :mod:`gearsweep.records` that it holds (``source``). The writer creates and
fills datasets from these specs, the readers read records back through them, and
``docs/store.md`` is generated from them (:func:`gearsweep.store.docs.store_reference`), with a
test that fails when the document and this module drift apart.

Groups
------
``ROOT``            root attributes of the file
``SWEEP_LINE``      ``/sweep/<line>``: one sweep line, one row per swept value
``MAP``             ``/map/<line>``: a two-parameter map, rows × swept values
``KEPT_POINT``      ``/points/<i>``: one ``points:`` entry with its time history
``RUN``             ``/run``: bookkeeping of an interrupted and resumed run
``STOCHASTIC``      ``/stochastic``: the stochastic study (seed 000 §3)
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

#: Store schema version. Version 2: layout as data, fixed-length status messages, per-line
#: units and forcing periods, per-draw status of Monte Carlo, verified quadrature. Version 3:
#: spectra and the 0–1 test per point, cases (`/sweep/<case>/<direction>`), maps (`/map/…`),
#: the observables of kept histories. Version 4: the range of every switching function per
#: point (`switch_range`, grazing) and the bifurcation events of each line (`/events`).
SCHEMA_VERSION = 5

NAN = math.nan

#: fixed byte length of a status message (UTF-8, truncated): rows are written in place
MESSAGE_BYTES = 256
#: fixed byte length of a name in a dimension-scale dataset (observables, state components)
NAME_BYTES = 64


@dataclass(frozen=True)
class DatasetSpec:
    """One dataset.

    Attributes
    ----------
    path : path inside its group (``"poincare"``, ``"samples/lle"``)
    dtype : numpy dtype string (``"f8"``, ``"i1"``, ``"S256"`` …)
    dims : dimension names; the first is the row axis of a ``row`` dataset
    units : units, or a template such as ``"{parameter_unit}"`` filled per group
    description : one line, written as the ``description`` attribute
    source : dotted attribute of the group's record that the dataset holds (None: ``value``)
    role : ``"row"`` written per point (sweep lines) or whole (other groups); ``"static"``
        written when the group is created (coordinates); ``"done"`` the completion flag,
        written last
    fill : value of not-yet-written entries
    codes : ``"motion"`` or ``"status"``: the dataset carries that code table as attribute
    when : for optional datasets, the condition under which they exist (see ``CONDITIONS``)
    scale : the dataset is the HDF5 dimension scale of its (single) dimension
    value : constant content of a static dataset without source (e.g. ``("low", "high")``)
    """

    path: str
    dtype: str
    dims: tuple[str, ...]
    units: str
    description: str
    source: str | None = None
    role: str = "row"
    fill: Any = 0
    codes: str | None = None
    when: str | None = None
    scale: bool = False
    value: tuple | None = None

    @property
    def name(self) -> str:
        return self.path.rsplit("/", 1)[-1]


@dataclass(frozen=True)
class AttrSpec:
    """One attribute: ``kind`` is str, int, float, bool, floats (1-D array) or json."""

    name: str
    kind: str
    description: str
    source: str | None = None


@dataclass(frozen=True)
class GroupSpec:
    """A group of the store: its path (``{line}``, ``{index}`` placeholders), datasets,
    attributes, and how many leading axes of its ``row`` datasets index rows."""

    path: str
    description: str
    datasets: tuple[DatasetSpec, ...]
    attrs: tuple[AttrSpec, ...] = field(default_factory=tuple)
    #: leading axes that index rows (1: a sweep line, 2: a map; 0: written whole)
    row_axes: int = 0

    def dataset(self, path: str) -> DatasetSpec:
        for spec in self.datasets:
            if spec.path == path:
                return spec
        raise KeyError(path)

    @property
    def rows(self) -> tuple[DatasetSpec, ...]:
        return tuple(d for d in self.datasets if d.role == "row")


def _f(path, dims, units, description, source=None, **kw) -> DatasetSpec:
    """A float64 dataset, NaN where not written."""
    kw.setdefault("fill", NAN)
    return DatasetSpec(path, "f8", dims, units, description, source, **kw)


def _i(path, dtype, dims, units, description, source=None, **kw) -> DatasetSpec:
    return DatasetSpec(path, dtype, dims, units, description, source, **kw)


ROOT = GroupSpec(
    "",
    "root of the store file: what was run, by what, when",
    (),
    (
        AttrSpec("gearsweep_version", "str", "version of gearsweep that wrote the store"),
        AttrSpec("schema_version", "int", "layout version (this document)"),
        AttrSpec("study", "str", "the study's name (`study:` of the study file)"),
        AttrSpec("model", "str", "registry name of the model"),
        AttrSpec("model_title", "str", "one-line description of the model and its source paper"),
        AttrSpec("config_yaml", "str", "the resolved study file, verbatim (defaults filled in)"),
        AttrSpec("created", "str", "UTC time the run started (ISO 8601)"),
        AttrSpec("elapsed_s", "float", "wall time of the run, all resumes together, s"),
        AttrSpec("command", "str", "the command line that ran the study"),
        AttrSpec("complete", "bool", "every point and the stochastic study are done"),
        AttrSpec("versions", "json", "versions of Python, numpy, scipy, numba, h5py"),
        AttrSpec("derived_params", "json", "values the model derived from the parameters"),
        AttrSpec(
            "model_params",
            "json",
            "the model's dimensionless parameters used (sweeps and points override some)",
        ),
        AttrSpec(
            "physical_params",
            "json",
            "the inputs in physical units they were converted from (`model.physical`; {} if none)",
        ),
        AttrSpec("jobs", "int", "worker processes asked for"),
        AttrSpec("jobs_used", "int", "worker processes used (1: in-process)"),
        AttrSpec("backend", "str", "loky or dask"),
        AttrSpec(
            "start_method",
            "str",
            "how the local worker processes started: fork or spawn ('' in-process or on Dask)",
        ),
        AttrSpec("resumes", "int", "times the run was resumed after an interruption"),
    ),
)

#: units of a line or a kept point, from the model
_UNIT_ATTRS = (
    AttrSpec("state_units", "json", "unit of each state component"),
    AttrSpec("time_unit", "str", "unit of the model's time (e.g. τ = ω_n t)"),
    AttrSpec("lle_unit", "str", "unit of the Lyapunov exponents (1 / time unit)"),
)

_LINE_ATTRS = (
    AttrSpec("parameter", "str", "swept parameter (a model parameter or `solver.<key>`)"),
    AttrSpec("parameter_symbol", "str", "its symbol in figures (e.g. b)"),
    AttrSpec("parameter_unit", "str", "its unit ('-' for dimensionless)"),
    AttrSpec("direction", "str", "independent, forward or backward"),
    AttrSpec("case", "str", "name of the line's case (`sweep.cases`; '' without cases)"),
    AttrSpec("case_index", "int", "position of the case in `sweep.cases` (0 without cases)"),
    AttrSpec(
        "case_overrides",
        "json",
        "the model parameters the case runs with (tables as [phase, value] lists; its "
        "physical inputs as `physical.<name>`; {} without cases)",
    ),
    AttrSpec("observable_symbols", "json", "symbol of each observable (e.g. λ)"),
    AttrSpec("observable_units", "json", "unit of each observable"),
    AttrSpec("spectral_symbols", "json", "symbol of each spectrum observable"),
    AttrSpec("spectral_units", "json", "unit of each spectrum observable"),
    AttrSpec("spectrum_window", "str", "FFT window of the spectra"),
    AttrSpec("spectrum_periods", "int", "forcing periods each spectrum is taken over"),
    AttrSpec("zero_one_test", "bool", "the 0–1 test was computed (`analysis.zero_one`)"),
    *_UNIT_ATTRS,
)

_ORDER_UNIT = "× forcing frequency"


def _spectral_statics() -> tuple[DatasetSpec, ...]:
    """Coordinates of the spectra: the spectrum observables, the order axis, peak ranks."""
    return (
        _i(
            "spectral",
            f"S{NAME_BYTES}",
            ("spectral",),
            "-",
            "observables with spectra (`analysis.spectrum.observables`)",
            role="static",
            scale=True,
        ),
        _f(
            "frequency",
            ("frequency",),
            _ORDER_UNIT,
            "frequency axis of the spectra in multiples of the forcing (mesh) frequency: "
            "0, 1/P, …, max_harmonic (P = spectrum_periods)",
            role="static",
            scale=True,
        ),
        _i(
            "peak",
            "i4",
            ("peak",),
            "-",
            "rank of a spectral peak (1 = largest)",
            role="static",
            scale=True,
        ),
    )


def _spectral_rows(lead: tuple[str, ...], prefix: str = "") -> tuple[DatasetSpec, ...]:
    """The per-point analyses of spectra and the 0–1 test (``lead``: the row axes)."""
    return (
        _f(
            "zero_one",
            lead,
            "-",
            "K of the 0–1 test for chaos on the Poincaré samples of the first Poincaré "
            "observable (near 0 regular, near 1 chaotic; NaN: not computed)",
            prefix + "zero_one",
        ),
        _f(
            "spectrum",
            (*lead, "spectral", "frequency"),
            "{spectral_units}",
            "one-sided amplitude spectrum (window-corrected: a tone on a bin reads its "
            "amplitude) over the first spectrum_periods analysed periods",
            prefix + "spectrum",
        ),
        _f(
            "peak_to_peak",
            (*lead, "spectral"),
            "{spectral_units}",
            "max − min of each spectrum observable over the same periods",
            prefix + "peak_to_peak",
        ),
        _f(
            "dominant_order",
            (*lead, "spectral", "peak"),
            _ORDER_UNIT,
            "orders of the largest spectral peaks (DC excluded), largest first; NaN-padded",
            prefix + "dominant_order",
        ),
        _f(
            "dominant_amplitude",
            (*lead, "spectral", "peak"),
            "{spectral_units}",
            "amplitudes of those peaks",
            prefix + "dominant_amplitude",
        ),
    )


SWEEP_LINE = GroupSpec(
    "sweep/{line}",
    "one sweep line; `<line>` is independent, forward or backward, or `<case>/<direction>` "
    "for a study with `sweep.cases`. Every dataset has one row per swept value, in sweep "
    "order",
    (
        _f(
            "values",
            ("values",),
            "{parameter_unit}",
            "swept values, in sweep order",
            role="static",
            scale=True,
        ),
        _i(
            "sample",
            "i4",
            ("sample",),
            "-",
            "index of a stroboscopic sample, oldest first",
            role="static",
            scale=True,
        ),
        _i(
            "observable",
            f"S{NAME_BYTES}",
            ("observable",),
            "-",
            "observable names",
            role="static",
            scale=True,
        ),
        _i(
            "exponent",
            "i4",
            ("exponent",),
            "-",
            "rank of a Lyapunov exponent (1 = largest)",
            role="static",
            scale=True,
        ),
        _i(
            "state",
            f"S{NAME_BYTES}",
            ("state",),
            "-",
            "state component names",
            role="static",
            scale=True,
        ),
        _i(
            "switch",
            f"S{NAME_BYTES}",
            ("switch",),
            "-",
            "switching-function names of the model (contacts, clearances, events)",
            role="static",
            scale=True,
        ),
        _i(
            "extreme",
            "S8",
            ("extreme",),
            "-",
            "least and greatest value",
            role="static",
            value=(b"min", b"max"),
            scale=True,
        ),
        _f(
            "poincare",
            ("values", "sample", "observable"),
            "{observable_units}",
            "stroboscopic samples at the forcing period after the transient, last analysed "
            "periods, NaN-padded",
            "poincare",
        ),
        _f(
            "lyapunov",
            ("values", "exponent"),
            "{lle_unit}",
            "leading Lyapunov exponents per unit model time",
            "lyapunov",
        ),
        _f(
            "rms",
            ("values", "observable"),
            "{observable_units}",
            "RMS of each observable over the analysed periods",
            "rms",
        ),
        _i(
            "motion",
            "i1",
            ("values",),
            "-",
            "motion class code (attribute motion_codes)",
            "motion",
            codes="motion",
        ),
        _i(
            "period",
            "i4",
            ("values",),
            "forcing periods",
            "detected period, 0 where none",
            "period",
        ),
        _i(
            "status",
            "i4",
            ("values",),
            "-",
            "0 ok, else a failure code (attribute status_codes)",
            "status",
            codes="status",
        ),
        _i(
            "status_message",
            f"S{MESSAGE_BYTES}",
            ("values",),
            "-",
            "failure message, UTF-8 ('' if ok)",
            "status_message",
            fill=b"",
        ),
        _f(
            "final_state",
            ("values", "state"),
            "{state_units}",
            "state at the end of the run (seeds continuation and resumes)",
            "final_state",
        ),
        _i(
            "n_events",
            "i8",
            ("values",),
            "-",
            "switching crossings located by the integrator",
            "n_events",
        ),
        _f(
            "forcing_period",
            ("values",),
            "{time_unit}",
            "forcing period T of the point (the Poincaré sampling interval)",
            "forcing_period",
        ),
        _i(
            "steps_per_period",
            "i4",
            ("values",),
            "-",
            "integration steps per forcing period",
            "steps_per_period",
        ),
        _f("compute_s", ("values",), "s", "wall time of the point in its worker", "compute_s"),
        _f(
            "switch_range",
            ("values", "switch", "extreme"),
            "-",
            "least and greatest value of each switching function over the analysed periods "
            "(the orbit touches surface i where they straddle 0; their sign changes along "
            "the line are grazings)",
            "switch_range",
        ),
        *_spectral_statics(),
        *_spectral_rows(("values",)),
        _i(
            "done",
            "u1",
            ("values",),
            "-",
            "1 once the row is computed and written (written last)",
            role="done",
        ),
    ),
    _LINE_ATTRS,
    row_axes=1,
)


def _map_dataset(d: DatasetSpec) -> DatasetSpec:
    if d.role == "static":
        return d
    return dataclasses.replace(d, dims=("row_values", *d.dims))


MAP = GroupSpec(
    "map/{line}",
    "a two-parameter map (`sweep.map`); `<line>` is independent, forward or backward (or "
    "`<case>/<direction>`). Rows are the values of `sweep.map.parameter` (`row_values`), "
    "columns those of `sweep.parameter` (`values`, in sweep order along each row); every "
    "dataset of a sweep line, with the leading `row` axis",
    (
        _f(
            "row_values",
            ("row_values",),
            "{row_parameter_unit}",
            "values of the map's second parameter, one per row",
            role="static",
            scale=True,
        ),
        *(_map_dataset(d) for d in SWEEP_LINE.datasets),
    ),
    (
        AttrSpec("row_parameter", "str", "the parameter of the rows (`sweep.map.parameter`)"),
        AttrSpec("row_parameter_symbol", "str", "its symbol in figures"),
        AttrSpec("row_parameter_unit", "str", "its unit"),
        *_LINE_ATTRS,
    ),
    row_axes=2,
)

KEPT_POINT = GroupSpec(
    "points/{index}",
    "one `points:` entry of the study file: a single parameter set with its time history",
    (
        _i(
            "component",
            f"S{NAME_BYTES}",
            ("component",),
            "-",
            "state component names",
            role="static",
            scale=True,
        ),
        _f(
            "t",
            ("history",),
            "{time_unit}",
            "sample times of the kept history (NaN after n_samples)",
            "t",
        ),
        _f(
            "state", ("history", "component"), "{state_units}", "state at the sample times", "state"
        ),
        _i("n_samples", "i8", (), "-", "samples of the history that were recorded", "n_samples"),
        _f("lyapunov", ("exponent",), "{lle_unit}", "leading Lyapunov exponents", "point.lyapunov"),
        _i(
            "motion",
            "i1",
            (),
            "-",
            "motion class code (attribute motion_codes)",
            "point.motion",
            codes="motion",
        ),
        _i("period", "i4", (), "forcing periods", "detected period, 0 where none", "point.period"),
        _i("status", "i4", (), "-", "0 ok, else a failure code", "point.status", codes="status"),
        _i(
            "status_message",
            f"S{MESSAGE_BYTES}",
            (),
            "-",
            "failure message ('' if ok)",
            "point.status_message",
            fill=b"",
        ),
        _f("final_state", ("component",), "{state_units}", "state at the end", "point.final_state"),
        _i("n_events", "i8", (), "-", "switching crossings located", "point.n_events"),
        _f("forcing_period", (), "{time_unit}", "forcing period T", "point.forcing_period"),
        _i(
            "steps_per_period",
            "i4",
            (),
            "-",
            "integration steps per forcing period",
            "point.steps_per_period",
        ),
        _f("compute_s", (), "s", "wall time in the worker", "point.compute_s"),
        _i(
            "observable",
            f"S{NAME_BYTES}",
            ("observable",),
            "-",
            "names of every observable of the model",
            role="static",
            scale=True,
        ),
        _f(
            "observables",
            ("history", "observable"),
            "{all_observable_units}",
            "every observable at the sample times",
            "observables",
        ),
        *_spectral_statics(),
        *_spectral_rows((), "point."),
        _i("done", "u1", (), "-", "1 once computed and written (written last)", role="done"),
    ),
    (
        AttrSpec("params", "json", "the model parameters of this point (all of them)"),
        AttrSpec("overrides", "json", "the entry as written under `points:`"),
        AttrSpec("observable_symbols", "json", "symbol of every observable of the model"),
        AttrSpec("observable_units", "json", "unit of every observable of the model"),
        AttrSpec("spectral_symbols", "json", "symbol of each spectrum observable"),
        AttrSpec("spectral_units", "json", "unit of each spectrum observable"),
        AttrSpec("spectrum_window", "str", "FFT window of the spectra"),
        AttrSpec("spectrum_periods", "int", "forcing periods each spectrum is taken over"),
        AttrSpec(
            "excitation_orders",
            "json",
            "[label, order] of each excitation frequency in multiples of the forcing frequency "
            "(the harmonics marked on spectra)",
        ),
        *_UNIT_ATTRS,
    ),
)

RUN = GroupSpec(
    "run",
    "bookkeeping of the run while it is incomplete (copied into the root attributes at the end)",
    (
        _f("elapsed_s", (), "s", "wall time spent so far, all sessions", "elapsed_s", fill=0.0),
        _i("resumes", "i4", (), "-", "times the run was resumed", "resumes"),
    ),
)

_P = "{parameter_unit}"
_V = "({parameter_unit})²"
_L = "{lle_unit}"


def _stats(prefix: str, source: str, when: str | None, method: str) -> tuple[DatasetSpec, ...]:
    """The per-cell statistics of one method (R, E[LLE], STD[LLE] with intervals, σc²)."""
    out = []
    for name, unit, label in (
        ("chaotic_index", "%", "R, the share of chaotic pairs"),
        ("lle_mean", _L, "E[LLE]"),
        ("lle_std", _L, "STD[LLE]"),
    ):
        source_name = f"{source}.{name}"
        out.append(
            _f(
                prefix + name,
                ("mean", "variance"),
                unit,
                f"{label} ({method})",
                source_name,
                when=when,
            )
        )
        out.append(
            _f(
                prefix + name + "_ci",
                ("mean", "variance", "bound"),
                unit,
                f"interval of {label.split(',')[0]} at the study's confidence ({method})",
                source_name + "_ci",
                when=when,
            )
        )
    out.append(
        _f(
            prefix + "critical_variance",
            ("mean",),
            _V,
            f"σc² per mean ({method}; NaN: not reached)",
            f"{source}.critical_variance",
            when=when,
        )
    )
    out.append(
        _f(
            prefix + "critical_variance_ci",
            ("mean", "bound"),
            _V,
            f"interval of σc² ({method}; `batch_probability`: Monte Carlo the order-statistics "
            "interval of the c-quantile at the interval confidence, 0 or NaN for an open end; "
            "quadrature the bounds from the map's resolution; NaN under `any_chaotic`)",
            f"{source}.critical_variance_ci",
            when=when,
        )
    )
    return tuple(out)


_Q = "quadrature."
_QV = "quadrature/verification/"

STOCHASTIC = GroupSpec(
    "stochastic",
    "the stochastic study (seed 000 §3). The SPEC paths (`chaotic_index`, `lle_mean`, …) hold "
    "the primary method: Monte Carlo when it ran, else quadrature; with `method: both` the "
    "quadrature's statistics are under `quadrature/`",
    (
        _f("mean", ("mean",), _P, "means μ of the random parameter", "mean", scale=True),
        _f("variance", ("variance",), _V, "variances σ²", "variance", scale=True),
        _i(
            "bound",
            "S8",
            ("bound",),
            "-",
            "ends of an interval",
            value=(b"low", b"high"),
            scale=True,
        ),
        *_stats("", "primary", None, "primary method"),
        _f(
            "critical_variance_band",
            ("mean", "bound"),
            _V,
            "10–90 % band of σc² over the Monte Carlo replicate batches (`batch_probability`; "
            "NaN under `any_chaotic`)",
            "monte_carlo.critical_variance_band",
            when="monte_carlo",
        ),
        _i(
            "n_valid",
            "i8",
            ("mean", "variance"),
            "-",
            "draws that computed and lie inside the parameter's range (Monte Carlo)",
            "monte_carlo.n_valid",
            when="monte_carlo",
        ),
        _f(
            "samples/values",
            ("mean", "variance", "draw"),
            _P,
            "drawn parameter values",
            "monte_carlo.sample_values",
            when="monte_carlo",
        ),
        _f(
            "samples/lle",
            ("mean", "variance", "draw"),
            _L,
            "LLE of each draw (NaN: failed)",
            "monte_carlo.sample_lle",
            when="monte_carlo",
        ),
        _i(
            "samples/motion",
            "i1",
            ("mean", "variance", "draw"),
            "-",
            "motion class of each draw",
            "monte_carlo.sample_motion",
            codes="motion",
            when="monte_carlo",
        ),
        _i(
            "samples/status",
            "i4",
            ("mean", "variance", "draw"),
            "-",
            "status of each draw (0 ok; see status_codes)",
            "monte_carlo.sample_status",
            codes="status",
            when="monte_carlo",
        ),
        *_stats("quadrature/", "quadrature", "both", "quadrature"),
        _f(
            "quadrature/map_chaotic_index",
            ("mean", "variance"),
            "%",
            "R of the map alone, before the verification correction",
            _Q + "map_chaotic_index",
            when="quadrature",
        ),
        _f(
            "quadrature/map_lle_mean",
            ("mean", "variance"),
            _L,
            "E[LLE] of the map alone",
            _Q + "map_lle_mean",
            when="quadrature",
        ),
        _f(
            "quadrature/map_lle_std",
            ("mean", "variance"),
            _L,
            "STD[LLE] of the map alone",
            _Q + "map_lle_std",
            when="quadrature",
        ),
        _f(
            "quadrature/uncovered_mass",
            ("mean", "variance"),
            "-",
            "probability outside the map but inside the valid range (not integrated)",
            _Q + "uncovered_mass",
            when="quadrature",
        ),
        _f(
            "quadrature/invalid_mass",
            ("mean", "variance"),
            "-",
            "probability outside the "
            "parameter's valid range (e.g. negative backlash; excluded, as Monte Carlo "
            "excludes such draws)",
            _Q + "invalid_mass",
            when="quadrature",
        ),
        _f(
            "quadrature/ess",
            ("mean", "variance"),
            "-",
            "effective number of verification draws of the cell",
            _Q + "ess",
            when="quadrature",
        ),
        _i(
            "quadrature/verification_rounds",
            "i4",
            ("mean",),
            "-",
            "verification rounds of each mean",
            _Q + "verification_rounds",
            when="quadrature",
        ),
        _i(
            "quadrature/disagreements",
            "i8",
            ("mean",),
            "-",
            "verification draws that disagreed with the map, all rounds",
            _Q + "disagreements",
            when="quadrature",
        ),
        _f(
            _QV + "values",
            ("check",),
            _P,
            "verification draws",
            _Q + "verification_values",
            when="quadrature",
        ),
        _f(_QV + "lle", ("check",), _L, "their LLE", _Q + "verification_lle", when="quadrature"),
        _i(
            _QV + "motion",
            "i1",
            ("check",),
            "-",
            "their motion class",
            _Q + "verification_motion",
            codes="motion",
            when="quadrature",
        ),
        _i(
            _QV + "period",
            "i4",
            ("check",),
            "forcing periods",
            "their period",
            _Q + "verification_period",
            when="quadrature",
        ),
        _i(
            _QV + "status",
            "i4",
            ("check",),
            "-",
            "their status",
            _Q + "verification_status",
            codes="status",
            when="quadrature",
        ),
        _i(
            _QV + "mean_index",
            "i4",
            ("check",),
            "-",
            "index of the mean they verify",
            _Q + "verification_mean_index",
            when="quadrature",
        ),
        _i(
            _QV + "round",
            "i4",
            ("check",),
            "-",
            "verification round (1, 2, …)",
            _Q + "verification_round",
            when="quadrature",
        ),
        _i(
            _QV + "disagree",
            "u1",
            ("check",),
            "-",
            "1 where the draw disagreed with the map of its round",
            _Q + "verification_disagree",
            when="quadrature",
        ),
        _f("map/values", ("map",), _P, "LLE map: parameter values (ascending)", "lle_map.values"),
        _f("map/lle", ("map",), _L, "LLE map: largest Lyapunov exponent", "lle_map.lle"),
        _i(
            "map/motion",
            "i1",
            ("map",),
            "-",
            "LLE map: motion class",
            "lle_map.motion",
            codes="motion",
        ),
        _i("map/period", "i4", ("map",), "forcing periods", "LLE map: period", "lle_map.period"),
        _i("map/status", "i4", ("map",), "-", "LLE map: status", "lle_map.status", codes="status"),
        _f(
            "critical_values",
            ("critical",),
            _P,
            "parameter values where the motion class changes (boundaries of the stable intervals)",
            "critical_values",
        ),
        _f("critical_curve/mean", ("curve",), _P, "means of the σc²(μ) curve", "curve.mean"),
        _f(
            "critical_curve/variance_monte_carlo",
            ("curve",),
            _V,
            "σc²(μ), Monte Carlo (NaN: not reached)",
            "curve.variance_monte_carlo",
            when="monte_carlo",
        ),
        _f(
            "critical_curve/variance_quadrature",
            ("curve",),
            _V,
            "σc²(μ), quadrature (NaN: not reached)",
            "curve.variance_quadrature",
            when="quadrature",
        ),
        _f(
            "critical_curve/variance_monte_carlo_band",
            ("curve", "bound"),
            _V,
            "10–90 % band of the Monte Carlo replicate batches' σc²(μ)",
            "curve.variance_monte_carlo_band",
            when="monte_carlo",
        ),
        _f(
            "critical_curve/variance_monte_carlo_ci",
            ("curve", "bound"),
            _V,
            "order-statistics interval of the Monte Carlo σc²(μ) (0 or NaN: open end)",
            "curve.variance_monte_carlo_ci",
            when="monte_carlo",
        ),
        _f(
            "critical_curve/variance_quadrature_ci",
            ("curve", "bound"),
            _V,
            "map-resolution bounds of the quadrature σc²(μ)",
            "curve.variance_quadrature_ci",
            when="quadrature",
        ),
    ),
    tuple(
        AttrSpec(name, kind, text, source=name)
        for name, kind, text in (
            ("parameter", "str", "the random parameter"),
            ("parameter_symbol", "str", "its symbol"),
            ("parameter_unit", "str", "its unit"),
            ("lle_unit", "str", "unit of the Lyapunov exponents"),
            ("distribution", "str", "normal, truncated_normal or uniform"),
            ("method", "str", "monte_carlo, quadrature or both"),
            ("primary_method", "str", "the method at the SPEC paths"),
            ("criterion", "str", "critical-variance criterion (batch_probability, any_chaotic)"),
            ("confidence", "float", "coverage of every interval (`interval_confidence`)"),
            (
                "batch_confidence",
                "float",
                "c of `batch_probability`: P(batch holds a chaotic pair) at σc²",
            ),
            ("batch_size", "int", "N of `batch_probability`: pairs per batch"),
            ("replicates", "int", "Monte Carlo replicate batches per mean"),
            ("r_tolerance", "float", "quadrature σc: level of R that counts as reached"),
            ("samples", "int", "Monte Carlo draws per cell"),
            ("seed", "int", "root of the SeedSequence of every draw"),
            ("map_range", "floats", "range of the LLE map"),
            (
                "kernel_calls",
                "int",
                "kernel calls of the stochastic study (a value repeated in a phase is one call)",
            ),
            ("calls_by_phase", "json", "kernel calls per phase"),
            ("failed_draws", "int", "Monte Carlo draws that failed or fell outside the range"),
            ("notes", "json", "what a reader of the numbers should know"),
        )
    ),
)

#: conditions of optional stochastic datasets, on a StochasticRecord
CONDITIONS = {
    "monte_carlo": lambda r: r.monte_carlo is not None,
    "quadrature": lambda r: r.quadrature is not None,
    "both": lambda r: r.monte_carlo is not None and r.quadrature is not None,
}

EVENTS = GroupSpec(
    "events",
    "bifurcation events found along the sweep lines (`analysis.events`; "
    "gearsweep.analysis.events), one entry per event, by line then by value",
    (
        _i(
            "line",
            f"S{NAME_BYTES}",
            ("event",),
            "-",
            "sweep line (`<case>/both` for hysteresis between its forward and backward lines)",
            "line",
        ),
        _i(
            "kind",
            "S32",
            ("event",),
            "-",
            "jump, hysteresis, period_doubling, grazing, chaos_onset or chaos_end",
            "kind",
        ),
        _f("lower", ("event",), "{parameter_unit}", "lower end of the bracket", "lower"),
        _f("upper", ("event",), "{parameter_unit}", "upper end of the bracket", "upper"),
        _f(
            "value",
            ("event",),
            "{parameter_unit}",
            "middle of the bracket: the event's location",
            "value",
        ),
        _i(
            "detail",
            f"S{MESSAGE_BYTES}",
            ("event",),
            "-",
            "what changes (in ascending "
            "parameter order), e.g. `P1 → P2`, `back_side_contact: starts crossing`",
            "detail",
        ),
        _i(
            "surface",
            f"S{NAME_BYTES}",
            ("event",),
            "-",
            "switching function of a grazing ('' otherwise)",
            "surface",
        ),
        _i("evaluations", "i4", ("event",), "-", "kernel calls of the bisection", "evaluations"),
        _i(
            "located",
            "u1",
            ("event",),
            "-",
            "1: the bracket is within the tolerance; 0: a "
            "point failed or the iteration limit was reached",
            "located",
        ),
        _f(
            "jump_size",
            ("event",),
            "-",
            "Hausdorff distance of the final bracket's Poincaré "
            "sets over the line's range (NaN: hysteresis)",
            "jump_size",
        ),
    ),
    (
        AttrSpec("parameter", "str", "swept parameter"),
        AttrSpec("parameter_unit", "str", "its unit"),
        AttrSpec(
            "tolerance",
            "json",
            "bracket width asked for per line (`analysis.events."
            "tolerance`, or 1/32 of the grid spacing)",
        ),
        AttrSpec("jump_fraction", "float", "`analysis.events.jump_fraction`"),
    ),
)

GROUPS = (ROOT, SWEEP_LINE, MAP, KEPT_POINT, RUN, STOCHASTIC, EVENTS)
