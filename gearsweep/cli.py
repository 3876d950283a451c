"""Command line (README, "Use"). Thin: parse, call, print, choose the exit code.

Heavy modules (numba, h5py, matplotlib, joblib) are imported inside the commands, so
``gearsweep --help`` and ``gearsweep validate`` start fast and compile nothing.

Exit codes: 0 done; 1 done but some points failed (recorded in the store); 2 bad command line
or study file (nothing written); 74 the store could not be written (full disk, I/O error; the
partial store is kept for ``--resume``); 130 interrupted by SIGINT, 143 by SIGTERM (store left
consistent and resumable).
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

import click
import yaml

EXIT_FAILED_POINTS = 1
EXIT_BAD_INPUT = 2
EXIT_STORE_WRITE = 74
EXIT_INTERRUPTED = 130


def _fail(message: str, code: int = EXIT_BAD_INPUT) -> None:
    click.echo(f"error: {message}", err=True)
    sys.exit(code)


def _load(config: str, overrides: tuple[str, ...]):
    from gearsweep.config import ConfigError, load_study

    try:
        return load_study(config, overrides)
    except ConfigError as exc:
        _fail(str(exc))


def _open(store: str):
    from gearsweep.store import StoreError, open_store

    try:
        return open_store(store)
    except StoreError as exc:
        _fail(str(exc))


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="gearsweep")
def main() -> None:
    """gearsweep: batch studies of nonlinear gear dynamics from YAML study files."""


def entry() -> None:
    """The command line (see :mod:`gearsweep.__main__`, which calls it): click's own
    exceptions become their messages and exit codes; an interrupt outside a run exits 130
    (click would print "Aborted!" and exit 1)."""
    try:
        code = main.main(standalone_mode=False)
    except (click.exceptions.Abort, KeyboardInterrupt):
        click.echo("interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code)
    sys.exit(code if isinstance(code, int) else 0)


# ------------------------------------------------------------------------------ run


@main.command()
@click.argument("config", type=click.Path(dir_okay=True))
@click.option(
    "--out",
    "out",
    type=click.Path(),
    default=None,
    help="Store path (default: results/<study>.h5).",
)
@click.option(
    "-j",
    "--jobs",
    type=click.IntRange(min=1, max=4096),
    default=None,
    help="Worker processes (default: run.jobs, else all cores).",
)
@click.option(
    "--backend",
    type=click.Choice(["loky", "dask"]),
    default=None,
    help="joblib backend (default: run.backend, else loky).",
)
@click.option("--scheduler", default=None, help="Dask scheduler address (with --backend dask).")
@click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="KEY.PATH=VALUE",
    help="Override a study-file value (repeatable), e.g. --set solver.periods=100.",
)
@click.option("--resume", is_flag=True, help="Continue an interrupted run of the same study.")
@click.option("--overwrite", is_flag=True, help="Replace an existing (or partial) store.")
@click.option("-q", "--quiet", is_flag=True, help="No progress bar, no summary.")
def run(config, out, jobs, backend, scheduler, overrides, resume, overwrite, quiet) -> None:
    """Run the study CONFIG and write its HDF5 store."""
    study = _load(config, overrides)
    from gearsweep.runner import RunError, run_study
    from gearsweep.store import StoreError, StoreWriteError

    out_path = Path(out) if out else Path("results") / f"{study.study}.h5"
    command = shlex.join(["gearsweep", *sys.argv[1:]]) if sys.argv else "gearsweep run"
    try:
        report = run_study(
            study,
            out_path,
            jobs=jobs,
            backend=backend,
            scheduler=scheduler,
            resume=resume,
            overwrite=overwrite,
            quiet=quiet,
            command=command,
        )
    except StoreWriteError as exc:
        _fail(
            f"{exc}; the partial store is kept: free some space and rerun with --resume",
            EXIT_STORE_WRITE,
        )
    except (RunError, StoreError) as exc:
        _fail(str(exc))
    if report.interrupted:
        click.echo(
            f"interrupted after {report.elapsed_s:.1f} s; partial store {report.store} "
            "(continue with --resume)",
            err=True,
        )
        sys.exit(report.exit_code)
    if report.note:
        click.echo(report.note, err=True)
    if not quiet:
        click.echo(_run_summary(study, report))
    if report.n_failed:
        click.echo(
            f"{report.n_failed} point(s) or draw(s) failed; their status and message "
            f"are in {report.store} (gearsweep info)",
            err=True,
        )
    sys.exit(report.exit_code)


def _line_summary(line) -> list[str]:
    from gearsweep.tables import interval_table

    rows = interval_table([line]).rows
    out = [
        f"\n{line.name} sweep of {line.parameter}: {len(rows)} interval(s) of motion",
        f"  {'from':>10} {'to':>10}  {'motion':<16} {'points':>6}  {'LLE range':>20}",
    ]
    shown = rows if len(rows) <= 40 else rows[:20] + [None] + rows[-19:]
    for r in shown:
        if r is None:
            out.append(f"  ... {len(rows) - 39} more in `gearsweep table`")
            continue
        rng = f"[{r[5]}, {r[6]}]"
        out.append(f"  {r[1]:>10} {r[2]:>10}  {r[3]:<16} {r[4]:>6}  {rng:>20}")
    return out


def _run_summary(study, report) -> str:
    from gearsweep.tables import critical_variance_table, stochastic_table

    lines = [
        f"{study.study}: {report.n_points} point(s) in {report.elapsed_s:.1f} s -> {report.store}"
    ]
    with _open(report.store) as r:
        for line in r.lines():
            lines += _line_summary(line)
        sto = r.stochastic()
    if sto is None:
        return "\n".join(lines)
    values = sto.critical_values
    cv = ", ".join(f"{v:.6f}" for v in values[:12]) or "none found"
    if values.size > 12:
        cv += f", ... ({values.size} in all; `gearsweep table` lists them)"
    lines.append(
        f"\nstochastic `{sto.parameter}` ({sto.distribution}, method {sto.method}): "
        f"critical values {cv}"
    )
    lines.append(f"  {sto.definition()}")
    for table in (critical_variance_table(sto), stochastic_table(sto)):
        width = max(len(h) for h in table.header) + 1
        lines.append("  " + " ".join(f"{h:>{width}}" for h in table.header))
        lines.extend("  " + " ".join(f"{c:>{width}}" for c in r) for r in table.rows[:60])
    lines.extend(f"note: {n}" for n in sto.notes)
    return "\n".join(lines)


# ------------------------------------------------------------------------------ validate


@main.command()
@click.argument("config", type=click.Path(dir_okay=True))
@click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="KEY.PATH=VALUE",
    help="Override a study-file value (repeatable).",
)
def validate(config, overrides) -> None:
    """Check CONFIG and print it resolved, with defaults filled in. Writes nothing."""
    from gearsweep.config import dump_study

    study = _load(config, overrides)
    click.echo(dump_study(study), nl=False)
    if study.solver.steps_per_period == "auto":
        click.echo(f"# steps_per_period auto: {_auto_steps_text(study)}")


def _auto_steps_text(study) -> str:
    """The steps per period ``auto`` gives: one number, or the range over the sweep."""
    steps = [study.solver_for(study.model.params.as_dict()).steps_per_period]
    if study.sweep is not None:
        steps += [
            study.settings_at(given)[1].steps_per_period for given, _ in study.sweep_points_sample()
        ]
    lo, hi = min(steps), max(steps)
    return f"{lo} steps per forcing period" if lo == hi else f"{lo} to {hi} steps per period"


# ------------------------------------------------------------------------------ plot


@main.command()
@click.argument("stores", nargs=-1, type=click.Path())
@click.option(
    "--format", "fmt", type=click.Choice(["png", "pdf", "svg"]), default="png", show_default=True
)
@click.option(
    "--kind",
    "kinds",
    multiple=True,
    help="Figure kind(s) to render (repeatable); `--kind list` lists the kinds.",
)
@click.option("--list-kinds", is_flag=True, help="List the figure kinds and exit.")
@click.option(
    "--out-dir",
    type=click.Path(file_okay=False),
    default=None,
    help="Output folder (default: <store folder>/<study>/).",
)
def plot(stores, fmt, kinds, list_kinds, out_dir) -> None:
    """Render the figures of each STORE (default: the newest store in results/)."""
    from gearsweep.plot import KINDS, kind_summaries, render

    if list_kinds or "list" in kinds:
        width = max(len(k) for k in KINDS)
        for name, text in kind_summaries().items():
            click.echo(f"{name:<{width}}  {text}")
        return
    for kind in kinds:
        if kind not in KINDS:
            _fail(f"--kind {kind!r}: unknown figure kind; valid kinds: {', '.join(KINDS)}")
    paths = [Path(s) for s in stores]
    if not paths:
        found = sorted(Path("results").glob("*.h5"), key=lambda p: p.stat().st_mtime)
        if not found:
            _fail("no store given and none in results/; run `gearsweep run CONFIG` first")
        paths = [found[-1]]
    for path in paths:
        with _open(path) as reader:
            written = render(reader, out_dir=out_dir, fmt=fmt, kinds=list(kinds) or None)
        if not written:
            click.echo(f"{path}: no figure fits this store")
        for w in written:
            click.echo(str(w))


# ------------------------------------------------------------------------------ info


def _assignments(values: dict) -> str:
    """``k = v`` pairs: numbers to 6 digits, null (an input left to its default rule) and
    other values as they are."""

    def text(v) -> str:
        if v is None:
            return "null"
        if isinstance(v, int | float) and not isinstance(v, bool):
            return f"{v:.6g}"
        return str(v)

    return ", ".join(f"{k} = {text(v)}" for k, v in values.items())


def _info_lines(reader) -> list[str]:
    from gearsweep.solvers.status import is_failure

    h = reader.header()
    state = "complete" if h.complete else "INCOMPLETE"
    if h.partial:
        state += (
            " (an interrupted or running run; continue it with `gearsweep run CONFIG "
            f"--out {str(h.path).removesuffix('.partial')} --resume`)"
        )
    out = [
        f"store     {h.path}",
        f"study     {h.study}  (model {h.model}: {h.model_title})",
        f"created   {h.created}  elapsed {h.elapsed_s:.1f} s  {state}",
        f"command   {h.command}",
        f"version   gearsweep {h.gearsweep_version}, schema {h.schema_version}; "
        + ", ".join(f"{k} {v}" for k, v in h.versions.items()),
        f"workers   {h.jobs_used} used of {h.jobs} ({h.backend}"
        + (f", {h.start_method}ed" if h.start_method else "")
        + f"); resumed {h.resumes} time(s)",
    ]
    if h.derived_params:
        out.append("derived   " + _assignments(h.derived_params))
    if h.physical_params:
        out.append("physical  " + _assignments(h.physical_params))
    for line in reader.lines():
        out.append(_info_line(line))
    for m in reader.maps():
        out.append(_info_map(m))
    events = reader.events()
    if events is not None:
        counts: dict[str, int] = {}
        for e in events.events:
            counts[e.kind] = counts.get(e.kind, 0) + 1
        kinds = ", ".join(f"{k} {n}" for k, n in counts.items()) or "none found"
        out.append(f"events    {len(events.events)} bifurcation events: {kinds}")
    points = reader.points()
    if points:
        failed = sum(1 for p in points if p.done and is_failure(p.status))
        done = sum(1 for p in points if p.done)
        out.append(f"points    {len(points)} kept time histories, {done} done, {failed} failed")
    sto = reader.stochastic()
    if sto is not None:
        out += _info_stochastic(sto)
    elif h.partial and h.journal_records:
        out.append(f"stochastic in progress: {h.journal_records} finished task(s) journaled")
    return out


def _class_counts(codes) -> str:
    """'periodic 180, chaotic 21': how many computed points of each motion class."""
    from gearsweep.analysis.classify import MOTION_NAMES

    return ", ".join(
        f"{MOTION_NAMES.get(int(c), c)} {int((codes == c).sum())}"
        for c in sorted(set(codes.tolist()))
    )


def _info_line(line) -> str:
    done = line.done
    counts = _class_counts(line.motion[done])
    rng = f"[{line.values.min():g}, {line.values.max():g}]" if line.n else "[]"
    pending = line.n - int(done.sum())
    return (
        f"sweep     {line.name}: {line.parameter} in {rng}, {line.n} points, "
        f"{int(done.sum())} done, {int(line.failed.sum())} failed"
        + (f", {pending} not computed" if pending else "")
        + f"; {counts}; compute {float(line.compute_s[done].sum()):.1f} s"
    )


def _info_map(m) -> str:
    from gearsweep.solvers.status import is_failure

    done = m.done
    counts = _class_counts(m.motion[done])
    n_row, n_col = m.shape
    failed = int((done & is_failure(m.status)).sum())
    return (
        f"map       {m.name}: {m.row_parameter} ({n_row} rows) x {m.parameter} ({n_col} "
        f"columns), {int(done.sum())} of {done.size} done, {failed} failed; {counts}"
    )


def _info_stochastic(sto) -> list[str]:
    import numpy as np

    out = [
        f"stochastic {sto.parameter} ~ {sto.distribution}, method {sto.method}: "
        f"{sto.mean.size} means x {sto.variance.size} variances, N = {sto.samples}; "
        f"{sto.critical_values.size} critical values; {sto.kernel_calls} kernel calls"
    ]
    mc, q = sto.monte_carlo, sto.quadrature
    if mc is not None:
        total = mc.sample_status.size
        out.append(
            f"  Monte Carlo: max R {np.nanmax(mc.chaotic_index):.2f} %; {mc.n_failed} of "
            f"{total} draws failed or out of range (valid draws per cell "
            f"{int(mc.n_valid.min())}–{int(mc.n_valid.max())} of {sto.samples})"
        )
    if q is not None:
        out.append(
            f"  quadrature: max R {np.nanmax(q.chaotic_index):.2f} %; "
            f"{int(q.disagreements.sum())} verification draws disagreed with the map "
            f"({q.verification_values.size} drawn); probability outside the map up to "
            f"{np.nanmax(q.uncovered_mass):.2g}, outside the valid range up to "
            f"{np.nanmax(q.invalid_mass):.2g}"
        )
    out.append(f"  {sto.definition()}")
    out.extend(f"  note: {n}" for n in sto.notes)
    return out


@main.command()
@click.argument("store", type=click.Path())
def info(store) -> None:
    """What STORE holds: study, model, parameters, sweeps, status counts, timings, versions.
    A store whose run was interrupted is described from its .partial file."""
    with _open(store) as reader:
        out = _info_lines(reader)
        out.append("study file (resolved):")
        out.extend("  " + line for line in reader.header().config_yaml.splitlines())
    click.echo("\n".join(out))


# ------------------------------------------------------------------------------ models


@main.command()
@click.argument("name", required=False)
def models(name) -> None:
    """List the models, or one model's parameters with meaning, unit, default and source."""
    from gearsweep.models import (
        ModelLoadError,
        canonical_name,
        get_model,
        is_plugin_spec,
        model_names,
    )

    if name is None:
        width = max(len(n) for n in model_names())
        for n in model_names():
            click.echo(f"{n:<{width}}  {get_model(n).title}")
        return
    try:
        m = get_model(canonical_name(name) if is_plugin_spec(name) else name)
    except KeyError:
        _fail(
            f"unknown model {name!r}; registered models: {', '.join(model_names())}; or a "
            "plug-in model file (./models/mine.py) or dotted path (pkg.mod:MODEL)"
        )
    except ModelLoadError as exc:
        _fail(f"plug-in model {exc}")
    for line in _model_lines(m):
        click.echo(line)


def _model_lines(m) -> list[str]:
    """What ``gearsweep models NAME`` prints: sizes, surfaces, parameters, physical inputs."""
    out = [f"{m.name}: {m.title}", f"module: {m.module}"]
    out.append(f"state ({m.dim}): {', '.join(m.state_names)}")
    out.append(f"observables: {', '.join(m.observables)}")
    if m.n_switch:
        kinds = ", ".join(
            f"{n} ({k})" for n, k in zip(m.switch_name_list(), m.switch_kind_list(), strict=True)
        )
        out.append(f"switching surfaces ({m.n_switch}): {kinds}")
    else:
        out.append("switching surfaces: none (a smooth model)")
    out.append(
        "steps per period `auto`: "
        + ("from the model's fastest frequency" if m.step_scales else "256 (no step scales)")
    )
    out.append("")
    for p in m.parameters:
        kind = f"choice: {', '.join(p.choices)}" if p.choices else p.kind
        out.append(f"{p.name}  [{p.unit}]  default {p.default_text()}  ({kind})")
        out.append(f"    {p.meaning}")
        out.append(f"    source: {p.source}")
    if m.physical is not None:
        out += ["", f"model.physical (converted to {', '.join(m.physical.produces)}):"]
        if m.physical.doc:
            out.append(f"    {m.physical.doc}")
        for p in m.physical.parameters:
            out.append(f"{p.name}  [{p.unit}]  default {p.default}")
            out.append(f"    {p.meaning}")
    return out


# ------------------------------------------------------------------------------ table


TABLE_NAMES = (
    "comparison",
    "stochastic",
    "critical_variance",
    "critical_curve",
    "critical_values",
    "intervals",
    "indicators",
    "events",
    "map",
)


@main.command()
@click.argument("store", type=click.Path())
@click.option(
    "--which",
    "which",
    multiple=True,
    type=click.Choice(TABLE_NAMES),
    help="Table(s) to print (repeatable; default: every table of the store).",
)
@click.option(
    "--csv",
    "as_csv",
    is_flag=True,
    help="Comma-separated values (one table: choose it with --which).",
)
def table(store, which, as_csv) -> None:
    """The study's result tables: the comparison with measured values (with `comparison:`);
    per mean, the chaotic index vs variance (seed 000 §3), the
    critical variances and values; the intervals of motion along each sweep line (per case),
    the agreement of the two chaos indicators (with the 0–1 test), the bifurcation events
    (with analysis.events), and per row of a map."""
    from gearsweep.tables import format_table, store_tables

    with _open(store) as reader:
        comparison = yaml.safe_load(reader.header().config_yaml).get("comparison")
        tables = store_tables(
            reader.lines(), reader.stochastic(), reader.maps(), reader.events(), comparison
        )
    if which:
        tables = [t for t in tables if t.name in which]
    if not tables:
        _fail(f"{store}: no {' or '.join(which) + ' ' if which else ''}table in this store")
    if as_csv and len(tables) > 1:
        _fail(
            f"--csv writes one table and this store has {len(tables)}: choose one with "
            f"--which ({', '.join(t.name for t in tables)})"
        )
    click.echo("\n".join(format_table(t, as_csv) for t in tables), nl=False)


# ------------------------------------------------------------------------------ recommend


@main.command()
@click.argument("store", type=click.Path())
@click.option(
    "--sigma",
    type=float,
    default=None,
    help="Production spread σ of the random parameter, in its unit (default: every σ of the "
    "study's variance grid).",
)
@click.option(
    "--max-chaotic",
    type=float,
    default=None,
    help="Largest acceptable chaotic index R, percent of the batch (default: the store's "
    "critical-variance definition, R* = 1 - (1 - c)^(1/N) under batch_probability: a batch "
    "of N pairs holds a chaotic pair with probability at most c; else 1).",
)
@click.option("--csv", "as_csv", is_flag=True, help="Comma-separated values instead of Markdown.")
def recommend(store, sigma, max_chaotic, as_csv) -> None:
    """Tolerance design from a store: the mean values of the random parameter that keep the
    chaotic index of a batch with spread σ at or below --max-chaotic and σc² per mean
    (stochastic study), and the stable intervals of each sweep line with their margins to
    the critical values."""
    from gearsweep.recommend import format_tables, recommend_tables

    with _open(store) as reader:
        try:
            tables = recommend_tables(reader, sigma, max_chaotic)
        except ValueError as exc:
            _fail(str(exc))
    click.echo(format_tables(tables, as_csv), nl=False)


# ------------------------------------------------------------------------------ stiffness

# GearPairGeometry field -> (command-line option, model.physical key)
_STIFFNESS_INPUTS = {
    "teeth": ("--teeth", "teeth_pinion, teeth_gear"),
    "module": ("--module", "module"),
    "face_width": ("--face-width", "face_width"),
    "pressure_angle_deg": ("--pressure-angle", "pressure_angle_deg"),
    "spiral_angle_deg": ("--spiral-angle", "spiral_angle_deg"),
    "shaft_angle_deg": ("--shaft-angle", "shaft_angle_deg"),
    "youngs": ("--youngs", "youngs_modulus"),
    "poisson": ("--poisson", "poisson_ratio"),
    "kind": ("--kind", None),
    "slices": ("--slices", None),
    "positions": ("--positions", None),
}


def _study_geometry(study: str) -> dict:
    """The geometry fields given in a study file's ``model.physical`` section."""
    from gearsweep.config import ConfigError
    from gearsweep.config._yaml import _parse_yaml, _read_text

    try:
        data = _parse_yaml(_read_text(study, study), study)
    except ConfigError as exc:
        _fail(str(exc))
    physical = data.get("model", {}).get("physical") if isinstance(data, dict) else None
    if not isinstance(physical, dict) or not physical:
        _fail(f"{study}: no `model.physical` section with the gear geometry (teeth_pinion, ...)")
    given = {}
    teeth = [physical.get("teeth_pinion"), physical.get("teeth_gear")]
    if any(t is not None for t in teeth):
        given["teeth"] = teeth
    for name, (_, key) in _STIFFNESS_INPUTS.items():
        if key and name != "teeth" and physical.get(key) is not None:
            given[name] = physical[key]
    for name, value in given.items():
        values = value if name == "teeth" else [value]
        for v in values:
            try:
                float(v)
            except (TypeError, ValueError):
                key = _STIFFNESS_INPUTS[name][1]
                _fail(f"{study}: `model.physical.{key}` = {v!r}: must be a number")
    return given


@main.command()
@click.argument("study", required=False, type=click.Path())
@click.option(
    "--teeth", nargs=2, type=int, default=None, help="Tooth numbers z1 z2 (pinion, gear)."
)
@click.option("--module", "module_", type=float, help="Module [m] (bevel: outer transverse m_e).")
@click.option("--face-width", type=float, help="Face width b [m].")
@click.option("--pressure-angle", type=float, help="Normal pressure angle [deg] (default 20).")
@click.option("--spiral-angle", type=float, help="Mean spiral angle [deg] (bevel; default 0).")
@click.option("--shaft-angle", type=float, help="Shaft angle [deg] (bevel; default 90).")
@click.option(
    "--kind",
    type=click.Choice(["spur", "bevel"]),
    default=None,
    help="Gear pair kind; default: bevel with a study file or when --spiral-angle or "
    "--shaft-angle is given, spur otherwise.",
)
@click.option("--youngs", type=float, help="Young's modulus E [Pa] (default 206e9).")
@click.option("--poisson", type=float, help="Poisson ratio ν (default 0.3).")
@click.option("--slices", type=int, default=None, help="Slices along the face (bevel; 20).")
@click.option("--positions", type=int, default=None, help="Phases per mesh period (200).")
@click.option(
    "--out",
    type=click.Path(dir_okay=False),
    default=None,
    help="CSV of K over one mesh period: `phase,stiffness`, the table a model's "
    "`stiffness_table: {file: ...}` reads.",
)
@click.option(
    "--normalise/--absolute",
    default=True,
    show_default=True,
    help="--out values K / K_mean (what the models' stiffness tables hold) or K in N/m.",
)
@click.option(
    "--plot", "plot_file", type=click.Path(dir_okay=False), help="Figure of K over 2 periods."
)
def stiffness(
    study,
    teeth,
    module_,
    face_width,
    pressure_angle,
    spiral_angle,
    shaft_angle,
    kind,
    youngs,
    poisson,
    slices,
    positions,
    out,
    normalise,
    plot_file,
) -> None:
    """Time-varying mesh stiffness of a spur or (spiral) bevel pair by the potential-energy
    method (bevel: slices of the virtual gears), with ISO 6336-1 method B for comparison.
    Geometry from the options (SI units, degrees) or from STUDY's `model.physical`
    (options override). Prints `name: value unit` lines (docs/models/mesh_stiffness.md)."""
    from gearsweep.mesh import GearPairGeometry, GeometryError, iso_stiffness, mesh_stiffness

    values = _study_geometry(study) if study else {}
    source = dict.fromkeys(values, "file")
    options = {
        "teeth": list(teeth) if teeth else None,
        "module": module_,
        "face_width": face_width,
        "pressure_angle_deg": pressure_angle,
        "spiral_angle_deg": spiral_angle,
        "shaft_angle_deg": shaft_angle,
        "youngs": youngs,
        "poisson": poisson,
        "kind": kind,
        "slices": slices,
        "positions": positions,
    }
    for name, value in options.items():
        if value is not None:
            values[name] = value
            source[name] = "option"

    def where(name: str) -> str:
        option, key = _STIFFNESS_INPUTS[name]
        if source.get(name) == "file" and key:
            return f"{study}: `model.physical.{key}`"
        return option if not study or not key else f"{option} (or `model.physical.{key}`)"

    for name in ("teeth", "module", "face_width"):
        if values.get(name) is None:
            _fail(f"{where(name)} is required: the gear geometry is incomplete")
    teeth_values = values.pop("teeth")
    if any(t is None for t in teeth_values):
        _fail(f"{where('teeth')}: both teeth_pinion and teeth_gear are needed")
    if "kind" not in values:
        angled = "spiral_angle_deg" in values or "shaft_angle_deg" in values
        values["kind"] = "bevel" if study or angled else "spur"
    n_positions = int(values.pop("positions", 200))
    if n_positions < 2:
        _fail(f"--positions must be at least 2, got {n_positions}")
    numbers = {k: (v if k in ("kind", "slices") else float(v)) for k, v in values.items()}
    try:
        geometry = GearPairGeometry(teeth=tuple(float(t) for t in teeth_values), **numbers)
    except GeometryError as exc:
        _fail(f"{where(exc.field)}: {exc.reason}")
    result = mesh_stiffness(geometry, n_positions)
    z_iso = result.virtual_teeth
    iso = iso_stiffness(
        z_iso,
        geometry.face_width,
        result.transverse_contact_ratio,
        geometry.pressure_angle_deg,
        abs(geometry.spiral_angle_deg),
        geometry.youngs,
    )
    lines = [
        f"kind: {geometry.kind}",
        f"teeth: {geometry.teeth[0]} {geometry.teeth[1]}",
        f"virtual_teeth: {z_iso[0]:.6g} {z_iso[1]:.6g}",
        f"contact_ratio: {result.contact_ratio:.6f}",
        f"transverse_contact_ratio: {result.transverse_contact_ratio:.6f}",
        f"face_contact_ratio: {result.face_contact_ratio:.6f}",
        f"mean_stiffness: {result.mean:.6e} N/m",
        f"min_stiffness: {result.min:.6e} N/m",
        f"max_stiffness: {result.max:.6e} N/m",
        f"relative_peak_to_peak: {result.relative_peak_to_peak:.6f}",
        f"single_pair_max_stiffness: {result.pair_stiffness.max():.6e} N/m",
        f"iso_single_stiffness: {iso.single:.6e} N/m",
        f"iso_mesh_stiffness: {iso.mesh:.6e} N/m",
    ]
    if out:
        table = result.table(normalise)
        unit = "K / K_mean" if normalise else "K [N/m]"
        header = [
            f"# gearsweep stiffness: {geometry}",
            f"# potential-energy mesh stiffness over one mesh period, {unit}",
            f"# mean {result.mean:.6e} N/m, min {result.min:.6e} N/m, max {result.max:.6e} N/m, "
            f"contact ratio {result.contact_ratio:.6f}",
            "phase,stiffness",
        ]
        rows = [f"{p:.8f},{v:.10g}" for p, v in table]
        try:
            Path(out).write_text("\n".join(header + rows) + "\n")
        except OSError as exc:
            _fail(f"--out {out}: cannot write ({exc.strerror or exc})")
        lines.append(f"table: {out}")
    if plot_file:
        from gearsweep.mesh.plot import plot_mesh_stiffness

        try:
            plot_mesh_stiffness(result, plot_file)
        except (OSError, ValueError) as exc:
            _fail(f"--plot {plot_file}: cannot write the figure ({exc})")
        lines.append(f"plot: {plot_file}")
    click.echo("\n".join(lines))


if __name__ == "__main__":  # pragma: no cover
    entry()
