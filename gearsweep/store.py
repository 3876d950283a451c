"""HDF5 result store (SPEC.md, "Result store"). The only module that writes HDF5.

A run writes into ``<out>.partial`` and renames it to ``<out>`` when every point is done, so a
finished store is never half-written. Each point is written as soon as its result arrives and
marked in ``done``; an interrupted run leaves a consistent ``.partial`` file that
``gearsweep run --resume`` continues.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from gearsweep import SCHEMA_VERSION, __version__
from gearsweep.analysis.classify import MOTION_CODES_JSON
from gearsweep.solvers.status import MESSAGES

STATUS_CODES_JSON = json.dumps({str(k): v for k, v in MESSAGES.items()})


class StoreError(Exception):
    """A store that cannot be read or resumed (message says why)."""


def partial_path(path: Path) -> Path:
    return path.with_name(path.name + ".partial")


def _versions() -> dict[str, str]:
    import numba
    import scipy

    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "h5py": h5py.__version__,
    }


class StoreWriter:
    """Writes one study's store.

    Parameters
    ----------
    path : final store path (``results/<study>.h5``)
    config_yaml : the resolved study file text
    study, model : names for the root attributes
    sweep : None, or dict with keys ``parameter``, ``parameter_label``, ``parameter_unit``,
        ``observables``, ``observable_labels``, ``observable_units``, ``state_names`` and
        ``lines``: {direction: values array in sweep order}
    sizes : dict with ``max_points``, ``exponents``, ``dim``
    command : the command line, recorded verbatim
    extra_attrs : more root attributes (derived parameters, run settings)
    resume : reopen an existing ``.partial`` written for the same ``config_yaml``
    """

    def __init__(
        self,
        path: Path,
        config_yaml: str,
        study: str,
        model: str,
        sweep: dict | None,
        sizes: dict,
        command: str,
        extra_attrs: dict[str, Any] | None = None,
        resume: bool = False,
    ) -> None:
        self.path = Path(path)
        self.tmp = partial_path(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if resume and self.tmp.exists():
            self.f = h5py.File(self.tmp, "r+")
            if self.f.attrs.get("config_yaml") != config_yaml:
                self.f.close()
                raise StoreError(
                    f"{self.tmp}: was written for a different study file; rerun with "
                    "--overwrite to start again"
                )
            return
        self.f = h5py.File(self.tmp, "w")
        a = self.f.attrs
        a["gearsweep_version"] = __version__
        a["schema_version"] = SCHEMA_VERSION
        a["study"] = study
        a["model"] = model
        a["config_yaml"] = config_yaml
        a["created"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
        a["elapsed_s"] = 0.0
        a["command"] = command
        a["complete"] = False
        a["versions"] = json.dumps(_versions())
        for key, value in (extra_attrs or {}).items():
            a[key] = value if isinstance(value, str | int | float) else json.dumps(value)
        if sweep is not None:
            self._create_sweep(sweep, sizes)

    def _create_sweep(self, sweep: dict, sizes: dict) -> None:
        g = self.f.create_group("sweep")
        g.attrs["parameter"] = sweep["parameter"]
        g.attrs["parameter_label"] = sweep["parameter_label"]
        for key in ("observables", "observable_labels", "observable_units", "state_names"):
            g.attrs[key] = json.dumps(sweep[key])
        n_obs = len(sweep["observables"])
        mp, k, dim = sizes["max_points"], sizes["exponents"], sizes["dim"]
        obs_units = ", ".join(sweep["observable_units"])
        for direction, values in sweep["lines"].items():
            d = g.create_group(direction)
            n = len(values)
            specs = [
                (
                    "values",
                    np.asarray(values, float),
                    sweep["parameter_unit"],
                    f"swept `{sweep['parameter']}` values, in sweep order",
                ),
                (
                    "poincare",
                    np.full((n, mp, n_obs), np.nan),
                    obs_units,
                    "stroboscopic samples of the observables at the forcing period, last "
                    "analysed periods, oldest first, NaN-padded",
                ),
                (
                    "lyapunov",
                    np.full((n, k), np.nan),
                    "1/τ",
                    "leading Lyapunov exponents per unit dimensionless time",
                ),
                (
                    "rms",
                    np.full((n, n_obs), np.nan),
                    obs_units,
                    "RMS of each observable over the analysed periods",
                ),
                ("motion", np.zeros(n, np.int8), "-", "motion class code (attribute motion_codes)"),
                (
                    "period",
                    np.zeros(n, np.int32),
                    "forcing periods",
                    "detected period, 0 where none",
                ),
                (
                    "status",
                    np.zeros(n, np.int32),
                    "-",
                    "0 ok, else a failure code (attribute status_codes)",
                ),
                (
                    "final_state",
                    np.full((n, dim), np.nan),
                    "state units",
                    "state at the end of the run (seeds continuation and resumes)",
                ),
                (
                    "n_events",
                    np.zeros(n, np.int64),
                    "-",
                    "switching crossings located by the integrator",
                ),
                ("compute_s", np.zeros(n, float), "s", "wall time of the point in its worker"),
                ("done", np.zeros(n, bool), "-", "point computed and written"),
            ]
            for name, data, units, description in specs:
                ds = d.create_dataset(name, data=data)
                ds.attrs["units"] = units
                ds.attrs["description"] = description
            d["motion"].attrs["motion_codes"] = MOTION_CODES_JSON
            d["status"].attrs["status_codes"] = STATUS_CODES_JSON
            d.create_dataset(
                "status_message", data=np.array([""] * n, dtype=object), dtype=h5py.string_dtype()
            )
            d["status_message"].attrs["units"] = "-"
            d["status_message"].attrs["description"] = "failure message per point ('' if ok)"
        self.f.flush()

    # -- points ---------------------------------------------------------------------------
    def done_mask(self, direction: str) -> np.ndarray:
        return self.f["sweep"][direction]["done"][()]

    def final_state(self, direction: str, index: int) -> np.ndarray:
        return self.f["sweep"][direction]["final_state"][index]

    def write_point(self, direction: str, index: int, result: dict) -> None:
        """Write one point's result (keys as produced by :mod:`gearsweep.runner`)."""
        d = self.f["sweep"][direction]
        pc = result["poincare"]
        row = np.full(d["poincare"].shape[1:], np.nan)
        row[: pc.shape[0]] = pc
        d["poincare"][index] = row
        d["lyapunov"][index] = result["lyapunov"]
        d["rms"][index] = result["rms"]
        d["motion"][index] = result["motion"]
        d["period"][index] = result["period"]
        d["status"][index] = result["status"]
        d["final_state"][index] = result["final_state"]
        d["n_events"][index] = result["n_events"]
        d["compute_s"][index] = result["compute_s"]
        d["status_message"][index] = result.get("message", "")
        d["done"][index] = True

    def write_history(
        self, i: int, params: dict, t: np.ndarray, state: np.ndarray, result: dict
    ) -> None:
        """A kept time history of ``points[i]`` (SPEC ``/points/<i>/t``, ``/state``)."""
        g = self.f.require_group("points")
        if str(i) in g:
            del g[str(i)]
        p = g.create_group(str(i))
        p.attrs["params"] = json.dumps(params)
        p.attrs["status"] = int(result["status"])
        p.attrs["lyapunov"] = np.asarray(result["lyapunov"], float)
        p.attrs["motion"] = int(result["motion"])
        p.attrs["period"] = int(result["period"])
        ds = p.create_dataset("t", data=t, compression="gzip")
        ds.attrs["units"] = "dimensionless time τ = ω_n t"
        ds.attrs["description"] = "sample times of the kept history"
        ds = p.create_dataset("state", data=state, compression="gzip")
        ds.attrs["units"] = "state units"
        ds.attrs["description"] = "state at the sample times"

    def write_stochastic(self, spec: dict, model, result: dict) -> None:
        """``/stochastic`` (SPEC.md): grid, chaotic index, LLE statistics, critical variance
        and values, Monte Carlo samples, the quadrature's LLE map and the σc²(μ) curve.

        With ``method: both`` the SPEC paths hold the Monte Carlo results (the paper's
        method) and ``/stochastic/quadrature/`` the quadrature ones."""
        if "stochastic" in self.f:
            del self.f["stochastic"]
        g = self.f.create_group("stochastic")
        par = model.parameter(spec["parameter"])
        methods = result["methods"]
        primary = methods[0]
        a = g.attrs
        a["parameter"] = spec["parameter"]
        a["parameter_label"] = par.symbol or spec["parameter"]
        a["distribution"] = spec["distribution"]
        a["method"] = spec["method"]
        a["primary_method"] = primary
        a["threshold"] = float(spec["threshold"])
        a["criterion"] = spec["critical_variance"]["criterion"]
        a["confidence"] = float(spec["critical_variance"]["confidence"])
        a["r_tolerance"] = float(spec["critical_variance"]["r_tolerance"])
        a["samples"] = int(spec["samples"])
        a["seed"] = int(spec["seed"])
        a["map_range"] = np.asarray(result["map_range"], float)
        a["draws_outside_range"] = int(result.get("draws_outside_range", 0))
        a["kernel_calls"] = int(result.get("kernel_calls", 0))
        a["kernel_calls_by_phase"] = json.dumps(result.get("calls", {}))
        a["critical_variance_criterion"] = (
            "Monte Carlo: smallest variance at which the Clopper-Pearson lower bound of R is "
            "above 0 (at least one chaotic draw, common random numbers); quadrature: smallest "
            "variance at which R exceeds r_tolerance"
        )
        unit = par.unit

        def put(path: str, data, units: str, description: str) -> None:
            ds = g.create_dataset(path, data=np.asarray(data))
            ds.attrs["units"] = units
            ds.attrs["description"] = description

        put("mean", result["mean"], unit, f"means of `{spec['parameter']}`")
        put("variance", result["variance"], f"({unit})²", "variances σ²")
        results = {"monte_carlo": result.get("monte_carlo"), "quadrature": result.get("quadrature")}
        for method in methods:
            r = results[method]
            prefix = "" if method == primary else "quadrature/"
            put(
                prefix + "chaotic_index",
                r["chaotic_index"],
                "%",
                f"R: share of pairs with LLE > threshold ({method})",
            )
            put(prefix + "lle_mean", r["lle_mean"], "1/τ", f"E[LLE] ({method})")
            put(prefix + "lle_std", r["lle_std"], "1/τ", f"STD[LLE] ({method})")
            put(
                prefix + "critical_variance",
                np.asarray(result[f"sigma_{method}_grid"]) ** 2,
                f"({unit})²",
                f"σc² per mean ({method}; NaN: not reached)",
            )
            if method == "monte_carlo":
                put(
                    "chaotic_index_ci",
                    r["chaotic_index_ci"],
                    "%",
                    "Clopper-Pearson interval of R at the stated confidence",
                )
                put("samples/values", r["samples_values"], unit, "drawn parameter values")
                put("samples/lle", r["samples_lle"], "1/τ", "LLE of each draw (NaN: failed)")
            else:
                put(
                    prefix + "uncovered_mass",
                    r["uncovered_mass"],
                    "-",
                    "probability mass outside the LLE map (should be ~0)",
                )
        put(
            "critical_values",
            result["critical_values"],
            unit,
            "parameter values where the LLE sign or the motion class changes",
        )
        m = result["map"]
        put("map/values", m.values, unit, "LLE map: parameter values (sorted)")
        put("map/lle", m.lle, "1/τ", "LLE map: largest Lyapunov exponent")
        put("map/motion", m.motion, "-", "LLE map: motion class code")
        put("map/period", m.period, "forcing periods", "LLE map: detected period")
        g["map/motion"].attrs["motion_codes"] = MOTION_CODES_JSON
        put("critical_curve/mean", result["curve_means"], unit, "means of the σc²(μ) curve")
        for method in methods:
            put(
                f"critical_curve/variance_{method}",
                np.asarray(result[f"sigma_{method}_curve"]) ** 2,
                f"({unit})²",
                f"σc²(μ) ({method}; NaN: not reached)",
            )
        self.f.flush()

    def flush(self) -> None:
        self.f.flush()

    def finish(self, elapsed_s: float) -> Path:
        """Mark complete, close, and move the store into place."""
        self.f.attrs["elapsed_s"] = float(self.f.attrs["elapsed_s"]) + elapsed_s
        self.f.attrs["complete"] = True
        self.f.close()
        os.replace(self.tmp, self.path)
        return self.path

    def close(self, elapsed_s: float) -> None:
        """Close an unfinished store (interrupted run), leaving the ``.partial`` file."""
        if self.f.id.valid:
            self.f.attrs["elapsed_s"] = float(self.f.attrs["elapsed_s"]) + elapsed_s
            self.f.close()


def open_store(path: str | Path) -> h5py.File:
    """Open a store for reading; refuse a newer schema with a message."""
    path = Path(path)
    if not path.exists():
        raise StoreError(f"{path}: no such store")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise StoreError(f"{path}: not an HDF5 store ({exc})") from None
    version = int(f.attrs.get("schema_version", -1))
    if version != SCHEMA_VERSION:
        f.close()
        raise StoreError(
            f"{path}: schema version {version}; this gearsweep {__version__} reads schema "
            f"version {SCHEMA_VERSION}"
        )
    return f


def summary(path: str | Path) -> dict[str, Any]:
    """What ``gearsweep info`` prints: study, model, parameters, sweeps, status counts."""
    with open_store(path) as f:
        a = f.attrs
        out: dict[str, Any] = {
            "store": str(path),
            "study": a["study"],
            "model": a["model"],
            "created": a["created"],
            "elapsed_s": float(a["elapsed_s"]),
            "complete": bool(a.get("complete", False)),
            "gearsweep_version": a["gearsweep_version"],
            "schema_version": int(a["schema_version"]),
            "command": a["command"],
            "versions": json.loads(a.get("versions", "{}")),
            "derived": json.loads(a.get("derived_params", "{}")),
            "config_yaml": a["config_yaml"],
            "sweeps": {},
            "points": sorted(f["points"].keys(), key=int) if "points" in f else [],
        }
        if "stochastic" in f:
            g = f["stochastic"]
            out["stochastic"] = {
                "parameter": g.attrs["parameter"],
                "distribution": g.attrs["distribution"],
                "method": g.attrs["method"],
                "means": int(g["mean"].shape[0]),
                "variances": int(g["variance"].shape[0]),
                "samples": int(g.attrs["samples"]),
                "critical_values": int(g["critical_values"].shape[0]),
                "kernel_calls": int(g.attrs.get("kernel_calls", 0)),
                "max_chaotic_index": float(np.nanmax(g["chaotic_index"][()]))
                if g["chaotic_index"].size
                else float("nan"),
            }
        if "sweep" in f:
            g = f["sweep"]
            codes = json.loads(MOTION_CODES_JSON)
            for direction in g:
                d = g[direction]
                values = d["values"][()]
                status = d["status"][()]
                motion = d["motion"][()]
                done = d["done"][()]
                out["sweeps"][direction] = {
                    "parameter": g.attrs["parameter"],
                    "n": int(len(values)),
                    "range": [float(values.min()), float(values.max())] if len(values) else [],
                    "done": int(done.sum()),
                    "failed": int(np.sum(done & (status != 0))),
                    "motion_counts": {
                        codes[str(c)]: int(np.sum(done & (motion == c)))
                        for c in sorted(set(motion[done].tolist()))
                    },
                    "compute_s": float(d["compute_s"][()].sum()),
                }
        return out
