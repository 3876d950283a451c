"""Command line (SPEC.md, "Command line"). Thin: parse, call, print, choose the exit code.

Heavy modules (numba, h5py, matplotlib, joblib) are imported inside the commands, so
``gearsweep --help`` and ``gearsweep validate`` start fast and compile nothing.

Exit codes: 0 done; 1 done but some points failed (recorded in the store); 2 bad command line
or study file (nothing written); 130 interrupted (store left resumable).
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

import click

EXIT_FAILED_POINTS = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


def _fail(message: str, code: int = EXIT_BAD_INPUT) -> None:
    click.echo(f"error: {message}", err=True)
    sys.exit(code)


def _load(config: str, overrides: tuple[str, ...]) -> dict:
    from gearsweep.config import ConfigError, load_study

    try:
        return load_study(config, overrides)
    except ConfigError as exc:
        _fail(str(exc))
        raise AssertionError from None  # unreachable


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="gearsweep")
def main() -> None:
    """gearsweep: batch studies of nonlinear gear dynamics from YAML study files."""


@main.command()
@click.argument("config", type=click.Path(dir_okay=False))
@click.option(
    "--out",
    "out",
    type=click.Path(dir_okay=False),
    default=None,
    help="Store path (default: results/<study>.h5).",
)
@click.option(
    "-j",
    "--jobs",
    type=click.IntRange(min=1),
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
@click.option("--overwrite", is_flag=True, help="Replace an existing store.")
@click.option("-q", "--quiet", is_flag=True, help="No progress bar, no summary.")
def run(config, out, jobs, backend, scheduler, overrides, resume, overwrite, quiet) -> None:
    """Run the study CONFIG and write its HDF5 store."""
    from gearsweep.runner import RunError, run_study
    from gearsweep.store import StoreError

    study = _load(config, overrides)
    out_path = Path(out) if out else Path("results") / f"{study['study']}.h5"
    command = shlex.join(["gearsweep", *sys.argv[1:]]) if sys.argv else "gearsweep run"
    try:
        report = run_study(
            study,
            out_path,
            jobs=jobs,
            backend=backend,
            scheduler=scheduler,
            resume=resume,
            overwrite=overwrite or resume,
            quiet=quiet,
            command=command,
        )
    except (RunError, StoreError) as exc:
        _fail(str(exc))
        return
    if report.interrupted:
        click.echo(
            f"interrupted after {report.elapsed_s:.1f} s; partial store {report.store} "
            "(continue with --resume)",
            err=True,
        )
        sys.exit(EXIT_INTERRUPTED)
    if not quiet:
        click.echo(_run_summary(study, report))
        if report.stochastic is not None:
            click.echo("\n" + _stochastic_summary(report.store))
    if report.n_failed:
        click.echo(
            f"{report.n_failed} point(s) failed; their status and message are in {report.store}",
            err=True,
        )
        sys.exit(EXIT_FAILED_POINTS)


def _run_summary(study: dict, report) -> str:
    from gearsweep.analysis.classify import intervals, motion_label

    lines = [
        f"{study['study']}: {report.n_points} point(s) in {report.elapsed_s:.1f} s "
        f"-> {report.store}"
    ]
    parameter = study["sweep"]["parameter"] if study.get("sweep") else None
    for direction, d in report.lines.items():
        runs = intervals(d["values"], d["motion"], d["period"])
        lines.append(f"\n{direction} sweep of {parameter}: {len(runs)} interval(s) of motion")
        lines.append(f"  {'from':>10} {'to':>10}  {'motion':<16} {'points':>6}  {'LLE range':>20}")
        lle = d["lyapunov"][:, 0] if d["lyapunov"].shape[1] else None
        order = sorted(range(len(d["values"])), key=lambda i: d["values"][i])
        pos = 0
        shown = runs if len(runs) <= 40 else runs[:20] + [None] + runs[-19:]
        positions = []
        for r in runs:
            positions.append(order[pos : pos + r["points"]])
            pos += r["points"]
        for r, idx in zip(runs, positions, strict=True):
            if r not in shown:
                continue
            rng = ""
            if lle is not None:
                vals = lle[idx]
                rng = f"[{vals.min():+.4f}, {vals.max():+.4f}]"
            lines.append(
                f"  {r['start']:>10.5g} {r['stop']:>10.5g}  "
                f"{motion_label(r['motion'], r['period']):<16} {r['points']:>6}  "
                f"{rng:>20}"
            )
        if len(runs) > 40:
            lines.append(f"  ... {len(runs) - 39} more in `gearsweep table {report.store}`")
    return "\n".join(lines)


def _stochastic_summary(store) -> str:
    from gearsweep.store import open_store
    from gearsweep.tables import critical_rows, stochastic_rows

    with open_store(store) as f:
        g = f["stochastic"]
        values = g["critical_values"][()]
        cv = ", ".join(f"{v:.6f}" for v in values[:12]) or "none found"
        if values.size > 12:
            cv += f", ... ({values.size} in all; `gearsweep table` lists them)"
        lines = [
            f"stochastic `{g.attrs['parameter']}` ({g.attrs['distribution']}, "
            f"method {g.attrs['method']}): critical values {cv}"
        ]
        for header, rows in (critical_rows(f), stochastic_rows(f)):
            width = max(len(h) for h in header) + 1
            lines.append("  " + " ".join(f"{h:>{width}}" for h in header))
            lines.extend("  " + " ".join(f"{c:>{width}}" for c in r) for r in rows[:60])
    return "\n".join(lines)


@main.command()
@click.argument("config", type=click.Path(dir_okay=False))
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

    click.echo(dump_study(_load(config, overrides)), nl=False)


@main.command()
@click.argument("stores", nargs=-1, type=click.Path(dir_okay=False))
@click.option(
    "--format", "fmt", type=click.Choice(["png", "pdf", "svg"]), default="png", show_default=True
)
@click.option("--kind", "kinds", multiple=True, help="Figure kind(s) to render (repeatable).")
@click.option(
    "--out-dir",
    type=click.Path(file_okay=False),
    default=None,
    help="Output folder (default: <store folder>/<study>/).",
)
def plot(stores, fmt, kinds, out_dir) -> None:
    """Render the figures of each STORE (default: the newest store in results/)."""
    from gearsweep.plot import KINDS, render
    from gearsweep.store import StoreError, open_store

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
        try:
            open_store(path).close()
        except StoreError as exc:
            _fail(str(exc))
        written = render(path, out_dir=out_dir, fmt=fmt, kinds=list(kinds) or None)
        if not written:
            click.echo(f"{path}: no figure fits this store")
        for w in written:
            click.echo(str(w))


@main.command()
@click.argument("store", type=click.Path(dir_okay=False))
def info(store) -> None:
    """What STORE holds: study, model, parameters, sweeps, status counts, timings, versions."""
    from gearsweep.store import StoreError, summary

    try:
        s = summary(store)
    except StoreError as exc:
        _fail(str(exc))
        return
    out = [
        f"store     {s['store']}",
        f"study     {s['study']}  (model {s['model']})",
        f"created   {s['created']}  elapsed {s['elapsed_s']:.1f} s  "
        f"{'complete' if s['complete'] else 'INCOMPLETE'}",
        f"command   {s['command']}",
        f"version   gearsweep {s['gearsweep_version']}, schema {s['schema_version']}; "
        + ", ".join(f"{k} {v}" for k, v in s["versions"].items()),
    ]
    if s["derived"]:
        out.append("derived   " + ", ".join(f"{k} = {v:.6g}" for k, v in s["derived"].items()))
    for direction, d in s["sweeps"].items():
        counts = ", ".join(f"{k} {v}" for k, v in d["motion_counts"].items())
        rng = f"[{d['range'][0]:g}, {d['range'][1]:g}]" if d["range"] else "[]"
        out.append(
            f"sweep     {direction}: {d['parameter']} in {rng}, {d['n']} points, "
            f"{d['done']} done, {d['failed']} failed; {counts}; "
            f"compute {d['compute_s']:.1f} s"
        )
    if "stochastic" in s:
        t = s["stochastic"]
        out.append(
            f"stochastic {t['parameter']} ~ {t['distribution']}, method {t['method']}: "
            f"{t['means']} means x {t['variances']} variances, N = {t['samples']}; "
            f"{t['critical_values']} critical values; max R {t['max_chaotic_index']:.2f} %; "
            f"{t['kernel_calls']} kernel calls"
        )
    if s["points"]:
        out.append(f"points    {len(s['points'])} kept time histories")
    out.append("study file (resolved):")
    out.extend("  " + line for line in s["config_yaml"].splitlines())
    click.echo("\n".join(out))


@main.command()
@click.argument("name", required=False)
def models(name) -> None:
    """List the models, or one model's parameters with meaning, unit, default and source."""
    from gearsweep.models import get_model, model_names

    if name is None:
        for n in model_names():
            click.echo(f"{n:<12} {get_model(n).title}")
        return
    try:
        m = get_model(name)
    except KeyError:
        _fail(f"unknown model {name!r}; registered models: {', '.join(model_names())}")
        return
    click.echo(f"{m.name}: {m.title}")
    click.echo(f"state: {', '.join(m.state_names)}; observables: {', '.join(m.observables)}\n")
    for p in m.parameters:
        default = "null" if p.default is None else p.default
        click.echo(f"{p.name}  [{p.unit}]  default {default}")
        click.echo(f"    {p.meaning}")
        click.echo(f"    source: {p.source}")


@main.command()
@click.argument("store", type=click.Path(dir_okay=False))
@click.option("--csv", "as_csv", is_flag=True, help="Comma-separated values instead of Markdown.")
def table(store, as_csv) -> None:
    """The study's result tables: per mean, the chaotic index vs variance (seed 000 §3), the
    critical variances; the intervals of motion along each sweep line."""
    from gearsweep.store import StoreError, open_store
    from gearsweep.tables import (
        critical_rows,
        critical_value_rows,
        format_table,
        interval_rows,
        stochastic_rows,
    )

    try:
        f = open_store(store)
    except StoreError as exc:
        _fail(str(exc))
        return
    blocks = []
    with f:
        if "stochastic" in f:
            blocks.append(stochastic_rows(f))
            blocks.append(critical_rows(f))
            blocks.append(critical_value_rows(f))
        if "sweep" in f:
            blocks.append(interval_rows(f))
    if not blocks:
        click.echo(f"{store}: no tables in this store")
        return
    click.echo("\n".join(format_table(h, r, as_csv) for h, r in blocks), nl=False)


if __name__ == "__main__":  # pragma: no cover
    main()
