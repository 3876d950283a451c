"""The stochastic part of a study (seed 000 §3): chaotic index, LLE statistics, critical
backlash values and critical variance, by Monte Carlo and by verified quadrature.

Every kernel call is an independent point from the model's initial state (a gear pair of the
batch starts from rest), computed by :class:`~gearsweep.runner.tasks.EvaluateValues` tasks.
Random numbers come from one ``SeedSequence(seed)``: Monte Carlo cell (i, j) of the (mean,
variance) grid uses child ``i * n_variances + j`` and curve mean k child ``n_cells + k``;
verification round r of mean i uses ``SeedSequence(seed, spawn_key=(VERIFY_KEY + r, i))``.
Nothing depends on the number of workers, and every task's result goes to the store's journal,
so a resumed run replays the same sequence without recomputing.

The draws whose values do not depend on the map (the first verification round, the Monte
Carlo draws) are handed to the pool at the start to run ahead on idle local workers
(:meth:`~gearsweep.runner.pool.TaskPool.prefetch`): the map's bisection rounds are mostly
one task each, which the parent computes itself, and its quadrature is its own work. With
``any_chaotic`` the Monte Carlo σc bisections, which need the final map but not the
quadrature's σc, run ahead while the parent finds the latter.

Steps
-----
1. **LLE map** on [lo, hi]: a uniform grid plus the means (so that σ² = 0 cells are exact),
   bisected where the class changes under the densities (``windows``) and where the chaotic
   flag changes (``sign``).
2. **Verification** (quadrature): per mean, stratified draws from the mixture of its cells'
   distributions check the map *between* its points. Draws that disagree are added to the
   map, its new boundaries bisected, and the mean is verified again with fresh draws (up to
   ``verification.rounds``). Each mean's last draws, which the final map does not depend on,
   correct the map's statistics as a control variate and give their intervals.
3. **Critical values**: every class boundary of the map bisected to ``quadrature.tolerance``.
4. **Monte Carlo**: N draws per cell; draws outside the parameter's range are not
   integrated and count as failed (status ``OUT_OF_RANGE``).
5. **Critical variance** per mean. ``batch_probability`` (gearsweep.analysis.batch): the
   chaotic edges of the whole map bisected to ``quadrature.tolerance``; quadrature by root
   finding on 1 − (1 − R(σ))^N = c, Monte Carlo from ``replicates`` batches of N pairs
   (grid mean i: ``SeedSequence(seed, spawn_key=(BATCH_KEY, 0, i))``, curve mean k:
   ``(BATCH_KEY, 1, k)``) on the map, the draws that decide each estimate checked by the
   kernel. ``any_chaotic``: quadrature by root finding on R(σ) = r_tolerance; Monte Carlo by
   bisection with common random numbers on the extreme draws of one batch.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import optimize
from scipy.special import ndtri

from gearsweep.analysis import batch
from gearsweep.analysis import stochastic as sto
from gearsweep.analysis.classify import is_chaotic
from gearsweep.config import Study
from gearsweep.models import get_model
from gearsweep.records import (
    CriticalCurveRecord,
    LLEMapRecord,
    MonteCarloRecord,
    QuadratureRecord,
    StochasticRecord,
)
from gearsweep.runner.plan import parameter_labels
from gearsweep.runner.pool import TaskPool
from gearsweep.runner.tasks import CriticalSigma, EvaluateValues, Evaluations
from gearsweep.solvers import status as st

#: points per worker task (whole blocks of the ensemble kernel: a multiple of 16 and 8 lanes)
CHUNK = 32
#: the default map covers the means ± this many standard deviations
MAP_SIGMAS = 8.0
#: most bisection rounds of one refinement phase
MAX_REFINE_ROUNDS = 60
#: spawn-key offset of the verification draws (Monte Carlo children use one-element keys)
VERIFY_KEY = 1 << 20
#: spawn key of the replicate batches of the batch criterion
BATCH_KEY = 1 << 21
#: rounds of kernel checks of the draws that decide the Monte Carlo σc (batch criterion)
CHECK_ROUNDS = 3


@dataclass
class _Verified:
    """Verification of one mean: its last round's draws and all its draws."""

    x: np.ndarray
    ev: Evaluations
    proposal: sto.VerificationProposal
    rounds: int = 0
    disagreements: int = 0


class StochasticDriver:
    """Runs the ``stochastic:`` section of a study on a :class:`TaskPool`.

    Parameters
    ----------
    pool : where the kernel calls run
    study : the resolved study (with a ``stochastic`` section)
    journal : the store's journal (finished tasks of an interrupted run), or None
    progress : called with the number of kernel calls each task brings
    """

    def __init__(self, pool: TaskPool, study: Study, journal=None, progress=None) -> None:
        self.pool = pool
        self.study = study
        self.spec = study.stochastic
        self.journal = journal
        self.progress = progress
        self.model = get_model(study.model.name)
        par = self.model.parameter(self.spec.parameter)
        self.lower, self.upper = par.minimum, par.maximum
        self.calls: dict[str, int] = {}
        self.means = self.spec.mean.values()
        self.variances = self.spec.variance.values()
        cv = self.spec.critical_variance
        self.curve_means = cv.means.values() if cv.means is not None else self.means
        self.methods = (
            ("monte_carlo", "quadrature") if self.spec.method == "both" else (self.spec.method,)
        )

    # -- kernel calls ----------------------------------------------------------------------

    def evaluate(self, values: np.ndarray, phase: str) -> Evaluations:
        """Kernel results at ``values`` (in order); counted under ``phase``.

        A value that occurs more than once (bit for bit: every draw of a σ² = 0 cell is its
        mean) is integrated once and its result repeated: the same inputs give the same numbers.
        The kernel calls counted are the distinct values. Without repeats the tasks are those
        of every value in order (their journal ids do not change)."""
        tasks, distinct, repeat = self._value_tasks(values)
        parts = self.pool.map(tasks, self.journal, self.progress)
        self.calls[phase] = self.calls.get(phase, 0) + len(distinct)
        ev = Evaluations.concatenate(parts)
        return ev if repeat is None else ev.take(repeat)

    def _value_tasks(self, values: np.ndarray) -> tuple[list, np.ndarray, np.ndarray | None]:
        """The tasks that :meth:`evaluate` runs for ``values``: (tasks, the distinct values in
        the order they first occur, the index of each value among them or None when all are
        distinct)."""
        values = np.ascontiguousarray(values, float)
        _, first, inverse = np.unique(values.view(np.int64), return_index=True, return_inverse=True)
        order = np.argsort(first)  # the distinct values in the order they first occur
        rank = np.empty_like(order)
        rank[order] = np.arange(order.size)
        distinct = values[first[order]]
        tasks = [
            EvaluateValues(self.study, self.spec.parameter, tuple(distinct[c : c + CHUNK].tolist()))
            for c in range(0, len(distinct), CHUNK)
        ]
        repeat = None if distinct.size == values.size else rank[inverse.reshape(-1)]
        return tasks, distinct, repeat

    def prefetch(self, lo: float, hi: float, children) -> None:
        """Hand the pool, to run ahead, the draws whose values do not depend on the map: the
        first verification round and the Monte Carlo draws (in the order they are needed).
        Local workers compute them while the map's small bisection rounds and this process's
        own quadrature leave them idle; nothing changes in the numbers."""
        values = []
        if "quadrature" in self.methods:
            draws = self._verification_draws(1, self._proposals(lo, hi))
            if draws:
                values.append(np.concatenate(list(draws.values())))
        if "monte_carlo" in self.methods:
            values.append(np.concatenate(self._monte_carlo_values(children)[3]))
        for v in values:
            self.pool.prefetch(self._value_tasks(v)[0], self.journal)

    def _merge(self, m: sto.LLEMap | None, x: np.ndarray, ev: Evaluations) -> sto.LLEMap:
        if m is None:
            return sto.LLEMap.from_points(x, ev.lle, ev.motion, ev.period)
        return m.merged(x, ev.lle, ev.motion, ev.period)

    # -- 1. the map ------------------------------------------------------------------------

    def map_range(self) -> tuple[float, float]:
        q_range = self.spec.quadrature.range
        if q_range is not None:
            return float(q_range[0]), float(q_range[1])
        sigma = max(float(np.sqrt(self.variances.max())), 1e-12)
        all_means = np.concatenate([self.means, self.curve_means])
        lo = float(all_means.min()) - MAP_SIGMAS * sigma
        hi = float(all_means.max()) + MAP_SIGMAS * sigma
        if self.lower is not None:
            lo = max(lo, self.lower)
        if self.upper is not None:
            hi = min(hi, self.upper)
        return lo, hi

    def cover(self) -> tuple[float, float]:
        """Where the densities of the grid have mass: the means ± MAP_SIGMAS σ_max."""
        sigma = float(np.sqrt(self.variances.max()))
        return (
            float(self.means.min()) - MAP_SIGMAS * sigma,
            float(self.means.max()) + MAP_SIGMAS * sigma,
        )

    def _bisect(self, m: sto.LLEMap, phase: str, candidates: Callable) -> sto.LLEMap:
        """Evaluate ``candidates(map)`` and merge, until none is left."""
        self.calls.setdefault(phase, 0)
        for _ in range(MAX_REFINE_ROUNDS):
            cand = candidates(m)
            if cand.size == 0:
                break
            m = self._merge(m, cand, self.evaluate(cand, phase))
        return m

    def refine(self, m: sto.LLEMap) -> sto.LLEMap:
        """Class changes under the densities down to ``refine_tolerance`` (narrow windows sit
        between them), then chaotic-flag changes down to ``tolerance`` (what R needs)."""
        q = self.spec.quadrature
        lo, hi = self.cover()

        def inside(c: np.ndarray) -> np.ndarray:
            return c[(c >= lo) & (c <= hi)]

        m = self._bisect(
            m,
            "windows",
            lambda mm: inside(sto.refine_candidates(mm, max(q.refine_tolerance, q.tolerance))),
        )
        return self._bisect(
            m, "sign", lambda mm: sto.chaotic_flag_candidates(mm, q.tolerance, lo, hi)
        )

    def build_map(self, lo: float, hi: float) -> sto.LLEMap:
        grid = np.linspace(lo, hi, self.spec.quadrature.grid_points)
        inside = self.means[(self.means >= lo) & (self.means <= hi)]
        x = np.unique(np.concatenate([grid, inside]))
        m = self._merge(None, x, self.evaluate(x, "grid"))
        return self.refine(m)

    # -- 2. verification -------------------------------------------------------------------

    def _valid_range(self, lo: float, hi: float) -> tuple[float, float]:
        return (
            lo if self.lower is None else max(lo, self.lower),
            hi if self.upper is None else min(hi, self.upper),
        )

    def verify(self, m: sto.LLEMap, lo: float, hi: float) -> tuple[sto.LLEMap, dict, list]:
        """Verification rounds (see the module docstring); returns the refined map, the
        last verification of each mean, and every draw as (round, mean index, x, ev,
        disagree) for the store.

        Round 1 draws from each mean's mixture of its cells' distributions; a later round,
        for the means whose draws disagreed, from a :class:`~sto.FocusedProposal` that puts
        half of its draws on the structure found around the disagreeing draws."""
        ver = self.spec.quadrature.verification
        q = self.spec.quadrature
        base = self._proposals(lo, hi)
        if not base:
            return m, {}, []
        proposals: dict[int, sto.VerificationProposal] = dict(base)
        spacing = (hi - lo) / max(q.grid_points - 1, 1)
        pad = 2.0 * max(q.refine_tolerance, q.tolerance)
        last: dict[int, _Verified] = {}
        log = []
        for r in range(1, ver.rounds + 1):
            if not proposals:
                break
            draws = self._verification_draws(r, proposals)
            ev = self.evaluate(np.concatenate(list(draws.values())), "verification")
            suspects, add_x, add_ev = {}, [], []
            for k, (i, x) in enumerate(draws.items()):
                evi = ev.take(slice(k * ver.draws, (k + 1) * ver.draws))
                bad = sto.disagreements(
                    m.predict(x), evi.lle, evi.motion, evi.period, ver.lle_tolerance
                )
                total = (last[i].disagreements if i in last else 0) + int(bad.sum())
                last[i] = _Verified(x, evi, proposals[i], r, total)
                log.append((r, i, x, evi, bad))
                if bad.any() and r < ver.rounds:
                    suspects[i] = x[bad]
                    ok = bad & (evi.status == st.OK)
                    add_x.append(x[ok])
                    add_ev.append(evi.take(ok))
            if add_x:
                m = self.refine(
                    self._merge(m, np.concatenate(add_x), Evaluations.concatenate(add_ev))
                )
            proposals = {
                i: sto.FocusedProposal(base[i], sto.suspect_intervals(m, pts, spacing, pad))
                for i, pts in suspects.items()
            }
        return m, last, log

    def _proposals(self, lo: float, hi: float) -> dict[int, sto.VerificationProposal]:
        """The first round's proposal of each mean (none without a positive variance, or
        where a mean's mixture has no probability on the map)."""
        positive = self.variances[self.variances > 0]
        vlo, vhi = self._valid_range(lo, hi)
        if not positive.size or not vlo < vhi:
            return {}
        base = {}
        for i, mu in enumerate(self.means):
            try:
                base[i] = sto.VerificationProposal(
                    self.spec.distribution, float(mu), positive, self.lower, vlo, vhi
                )
            except ValueError:  # no probability on the map: nothing to verify there
                continue
        return base

    def _verification_draws(self, round_: int, proposals: dict) -> dict[int, np.ndarray]:
        """Round ``round_``'s stratified draws of each mean of ``proposals``."""
        n = self.spec.quadrature.verification.draws
        return {i: p.stratified_sample(self._rng(round_, i), n) for i, p in proposals.items()}

    def _rng(self, round_: int, mean_index: int) -> np.random.Generator:
        seq = np.random.SeedSequence(self.spec.seed, spawn_key=(VERIFY_KEY + round_, mean_index))
        return np.random.default_rng(seq)

    def quadrature(
        self, m: sto.LLEMap, lo: float, hi: float, last: dict, log: list
    ) -> QuadratureRecord:
        """Verified quadrature statistics of every cell."""
        conf = self.spec.critical_variance.interval_confidence
        shape = (len(self.means), len(self.variances))
        out = {k: np.full(shape, np.nan) for k in _QUAD_CELL}
        out.update({k: np.full(shape + (2,), np.nan) for k in _QUAD_CI})
        for i, mu in enumerate(self.means):
            for j, var in enumerate(self.variances):
                dist = sto.Distribution(self.spec.distribution, float(mu), float(var), self.lower)
                plain = sto.quadrature_statistics(m, dist, valid=(self.lower, self.upper))
                out["uncovered_mass"][i, j] = plain["uncovered_mass"]
                out["invalid_mass"][i, j] = plain["invalid_mass"]
                est = self._cell_estimate(m, dist, plain, last.get(i), conf)
                for key in _QUAD_CELL[2:]:
                    out[key][i, j] = est[key]
                for key in _QUAD_CI:
                    out[key][i, j] = est[key]
        n = len(self.means)
        cat = lambda f: np.concatenate([f(d) for d in log]) if log else np.empty(0)  # noqa: E731
        return QuadratureRecord(
            **out,
            critical_variance=np.full(n, np.nan),
            critical_variance_ci=np.full((n, 2), np.nan),
            verification_rounds=np.array([last[i].rounds if i in last else 0 for i in range(n)]),
            disagreements=np.array([last[i].disagreements if i in last else 0 for i in range(n)]),
            verification_values=cat(lambda d: d[2]),
            verification_lle=cat(lambda d: d[3].lle),
            verification_motion=cat(lambda d: d[3].motion),
            verification_period=cat(lambda d: d[3].period),
            verification_status=cat(lambda d: d[3].status),
            verification_mean_index=cat(lambda d: np.full(d[2].size, d[1])),
            verification_round=cat(lambda d: np.full(d[2].size, d[0])),
            verification_disagree=cat(lambda d: d[4]),
        )

    @staticmethod
    def _cell_estimate(m, dist, plain: dict, ver: _Verified | None, conf: float) -> dict:
        """One cell: a point mass is exact (its mean is a map point); a spread distribution
        is the map corrected by its mean's last verification draws."""
        est = {
            "map_chaotic_index": plain["chaotic_index"],
            "map_lle_mean": plain["lle_mean"],
            "map_lle_std": plain["lle_std"],
            "chaotic_index": plain["chaotic_index"],
            "lle_mean": plain["lle_mean"],
            "lle_std": plain["lle_std"],
            "ess": 0.0,
        }
        for key in _QUAD_CI:
            base = key.removesuffix("_ci")
            est[key] = (est[base], est[base])
        if dist.variance == 0 or ver is None:
            return est
        ok = ver.ev.status == st.OK
        if ok.sum() < 2:
            return est
        try:
            cv = sto.control_variate_statistics(
                m, dist, ver.proposal, ver.x[ok], ver.ev.lle[ok], ver.ev.chaotic[ok], conf
            )
        except ValueError:  # the cell has no probability on the map
            return est
        est.update({k: cv[k] for k in ("chaotic_index", "lle_mean", "lle_std", "ess", *_QUAD_CI)})
        # the corrected R is unbiased but may leave [0, 100] % when the correction is noisy;
        # a share of pairs outside it means nothing to a reader, so it is clipped
        est["chaotic_index"] = float(np.clip(est["chaotic_index"], 0.0, 100.0))
        return est

    # -- 4. Monte Carlo --------------------------------------------------------------------

    def children(self) -> list[np.random.SeedSequence]:
        n_cells = len(self.means) * len(self.variances)
        return np.random.SeedSequence(self.spec.seed).spawn(n_cells + len(self.curve_means))

    def _monte_carlo_values(self, children) -> tuple:
        """(values (means, variances, N), outside the parameter's range (same shape), cells
        whose N draws are one value (means * variances,), the values to integrate per cell)."""
        n, nv = self.spec.samples, len(self.variances)
        shape = (len(self.means), nv)
        values = np.empty(shape + (n,))
        for i, mu in enumerate(self.means):
            for j, var in enumerate(self.variances):
                rng = np.random.default_rng(children[i * nv + j])
                dist = sto.Distribution(self.spec.distribution, mu, var, self.lower)
                values[i, j] = dist.sample(rng, n)
        outside = np.zeros(values.shape, bool)
        if self.lower is not None:
            outside |= values < self.lower
        if self.upper is not None:
            outside |= values > self.upper
        # a variance of 0 gives n equal draws: compute the point once
        flat, out_flat = values.reshape(-1, n), outside.reshape(-1, n)
        single = np.all(flat == flat[:, :1], axis=1)
        todo = [row[:1] if s else row[~o] for row, s, o in zip(flat, single, out_flat, strict=True)]
        return values, outside, single, todo

    def monte_carlo(self, children) -> MonteCarloRecord:
        n = self.spec.samples
        values, outside, single, todo = self._monte_carlo_values(children)
        out_flat = outside.reshape(-1, n)
        ev = self.evaluate(np.concatenate(todo), "monte_carlo_draws")
        res = {k: np.full(out_flat.shape, fill, dt) for k, fill, dt in _DRAW_FIELDS}
        pos = 0
        for row, (s, o) in enumerate(zip(single, out_flat, strict=True)):
            take = np.ones(n, bool) if s else ~o
            count = 1 if s else int(take.sum())
            for key in ("lle", "motion", "status"):
                res[key][row, take] = getattr(ev, key)[pos : pos + count]
            pos += count
        res["status"][out_flat] = st.OUT_OF_RANGE
        res = {k: v.reshape(values.shape) for k, v in res.items()}
        return self._mc_record(values, res)

    def _mc_record(self, values: np.ndarray, res: dict) -> MonteCarloRecord:
        conf = self.spec.critical_variance.interval_confidence
        shape = values.shape[:2]
        cell = {k: np.full(shape, np.nan) for k in ("chaotic_index", "lle_mean", "lle_std")}
        ci = {k: np.full(shape + (2,), np.nan) for k in _QUAD_CI}
        n_valid = np.zeros(shape, np.int64)
        for i in range(shape[0]):
            for j in range(shape[1]):
                valid = res["status"][i, j] == st.OK
                chaotic = is_chaotic(res["motion"][i, j])
                s = sto.monte_carlo_statistics(res["lle"][i, j], chaotic, valid, conf)
                for key in cell:
                    cell[key][i, j] = s[key]
                for key in ci:
                    ci[key][i, j] = s[key]
                n_valid[i, j] = s["n_valid"]
        return MonteCarloRecord(
            **cell,
            **ci,
            n_valid=n_valid,
            critical_variance=np.full(shape[0], np.nan),
            critical_variance_ci=np.full((shape[0], 2), np.nan),
            critical_variance_band=np.full((shape[0], 2), np.nan),
            sample_values=values,
            sample_lle=res["lle"],
            sample_motion=res["motion"],
            sample_status=res["status"],
        )

    # -- 5. critical variance --------------------------------------------------------------

    def quadrature_sigma(self, m: sto.LLEMap, mus: np.ndarray, lo: float, hi: float) -> np.ndarray:
        """σc per mean: root of R(σ) = r_tolerance, for σ up to where the mass outside the map
        stays below 1 % of r_tolerance (uncovered tails cannot decide the answer)."""
        r_tol = self.spec.critical_variance.r_tolerance
        z_cover = float(ndtri(1.0 - 0.005 * r_tol))
        out = np.full(len(mus), np.nan)
        for k, mu in enumerate(mus):
            sigma_max = min(mu - lo, hi - mu) / z_cover
            if sigma_max > 0:
                out[k] = sto.critical_sigma_quadrature(
                    m, self.spec.distribution, float(mu), r_tol, self.lower, sigma_max=sigma_max
                )
        return out

    def monte_carlo_sigma(
        self, m: sto.LLEMap, mus: np.ndarray, seeds: list, phase: str
    ) -> np.ndarray:
        """σc per mean by bisection with common random numbers (one task per mean)."""
        results = self.pool.map(self._sigma_tasks(m, mus, seeds), self.journal, self.progress)
        self.calls[phase] = sum(r.calls for r in results)
        return np.array([r.sigma for r in results])

    def _sigma_tasks(self, m: sto.LLEMap, mus: np.ndarray, seeds: list) -> list[CriticalSigma]:
        """The tasks of :meth:`monte_carlo_sigma`."""
        n = self.spec.samples
        chaotic_x = m.values[m.chaotic]
        tasks = []
        for mu, seq in zip(mus, seeds, strict=True):
            u = np.random.default_rng(seq).random(n)
            u_ext = (float(u.min()), float(u.max()))
            sigma_max = mc_sigma_max(
                self.spec.distribution, self.lower, float(mu), u_ext, chaotic_x
            )
            tasks.append(
                CriticalSigma(
                    self.study,
                    self.spec.parameter,
                    self.spec.distribution,
                    float(mu),
                    u_ext,
                    sigma_max,
                    self.lower,
                )
            )
        return tasks

    # -- all of it -------------------------------------------------------------------------

    def run(self, critical_values: bool = True) -> StochasticRecord:
        """Every result of the section. ``critical_values=False`` skips the bisection of the
        class boundaries (the benchmark counts only what R and σc need)."""
        lo, hi = self.map_range()
        children = self.children()
        self.prefetch(lo, hi, children)
        m = self.build_map(lo, hi)
        quad = None
        if "quadrature" in self.methods:
            m, last, log = self.verify(m, lo, hi)
        if critical_values:
            q = self.spec.quadrature
            m = self._bisect(m, "class", lambda mm: sto.refine_candidates(mm, q.tolerance))
        batched = self.spec.critical_variance.criterion == "batch_probability"
        if batched:
            m, sigmas = self.batch_sigmas(m, lo, hi)
            if critical_values:  # class boundaries the edge bisection and checks added
                size = m.values.size
                m = self._bisect(m, "class", lambda mm: sto.refine_candidates(mm, q.tolerance))
                if m.values.size != size:
                    sigmas = self._batch_estimates(m, lo, hi)
        if "quadrature" in self.methods:
            quad = self.quadrature(m, lo, hi, last, log)
        mc = self.monte_carlo(children) if "monte_carlo" in self.methods else None
        curve = CriticalCurveRecord(self.curve_means)
        if batched:
            self._store_batch_sigmas(sigmas, mc, quad, curve)
            return self._record(m, lo, hi, mc, quad, curve)
        no_interval = np.full((len(self.curve_means), 2), np.nan)  # any_chaotic: none
        if mc is not None:
            nv, n_cells = len(self.variances), len(self.means) * len(self.variances)
            jmax = int(np.argmax(self.variances))
            grid_seeds = [children[i * nv + jmax] for i in range(len(self.means))]
            curve_seeds = [children[n_cells + k] for k in range(len(self.curve_means))]
            # the Monte Carlo bisections run ahead while this process finds the quadrature's
            self.pool.prefetch(
                self._sigma_tasks(m, self.means, grid_seeds)
                + self._sigma_tasks(m, self.curve_means, curve_seeds),
                self.journal,
            )
        if quad is not None:
            quad.critical_variance = self.quadrature_sigma(m, self.means, lo, hi) ** 2
            curve.variance_quadrature = self.quadrature_sigma(m, self.curve_means, lo, hi) ** 2
            curve.variance_quadrature_ci = no_interval
        if mc is not None:
            curve.variance_monte_carlo_band = curve.variance_monte_carlo_ci = no_interval
            mc.critical_variance = (
                self.monte_carlo_sigma(m, self.means, grid_seeds, "monte_carlo_sigma_grid") ** 2
            )
            curve.variance_monte_carlo = (
                self.monte_carlo_sigma(m, self.curve_means, curve_seeds, "monte_carlo_sigma_curve")
                ** 2
            )
        return self._record(m, lo, hi, mc, quad, curve)

    # -- 5b. critical variance by the batch criterion ------------------------------------

    @property
    def batch_size(self) -> int:
        n = self.spec.critical_variance.batch_size
        return int(self.spec.samples if n is None else n)

    def batch_uniforms(self, which: int, index: int) -> np.ndarray:
        """(K, N) uniforms of the replicate batches of grid mean ``index`` (which 0) or curve
        mean ``index`` (which 1): ``SeedSequence(seed, spawn_key=(BATCH_KEY, which, index))``."""
        cv = self.spec.critical_variance
        seq = np.random.SeedSequence(self.spec.seed, spawn_key=(BATCH_KEY, which, index))
        return batch.replicate_uniforms(seq, cv.replicates, self.batch_size)

    def _batch_estimates(
        self, m: sto.LLEMap, lo: float, hi: float, methods: tuple[str, ...] | None = None
    ) -> dict:
        """σc of every grid and curve mean on the map ``m``, by ``methods`` (default: the
        study's)."""
        methods = self.methods if methods is None else methods
        cv = self.spec.critical_variance
        level = batch.batch_level(cv.confidence, self.batch_size)
        # σ up to where the mass beyond the map is r*/2 on either side: there the map's σc
        # treats it as not chaotic and the interval's lower end as chaotic
        z_cover = float(-ndtri(0.5 * level))
        unknown = []
        if self.lower is None or self.lower < lo:
            unknown.append((-np.inf if self.lower is None else float(self.lower), lo))
        if self.upper is None or self.upper > hi:
            unknown.append((hi, np.inf if self.upper is None else float(self.upper)))
        intervals = sto.chaotic_intervals(m)
        out: dict = {"quadrature": {}, "monte_carlo": {}}
        for which, mus in ((0, self.means), (1, self.curve_means)):
            for k, mu in enumerate(mus):
                mu = float(mu)
                # both methods stop at the same σ (their "not reached" means the same)
                sigma_max = min(mu - lo, hi - mu) / z_cover
                if "quadrature" in methods:
                    q = (float("nan"), (float("nan"), float("nan")))
                    if sigma_max > 0:
                        q = batch.critical_sigma_batch_quadrature(
                            m,
                            intervals,
                            self.spec.distribution,
                            mu,
                            level,
                            self.lower,
                            sigma_max,
                            unknown,
                        )
                    out["quadrature"][which, k] = q
                if "monte_carlo" in methods:
                    out["monte_carlo"][which, k] = batch.batch_replicates(
                        intervals,
                        self.spec.distribution,
                        mu,
                        self.batch_uniforms(which, k),
                        self.lower,
                        (lo, hi),
                        cv.confidence,
                        cv.interval_confidence,
                        sigma_max,
                    )
        return out

    def batch_sigmas(self, m: sto.LLEMap, lo: float, hi: float) -> tuple[sto.LLEMap, dict]:
        """σc of both methods by the batch criterion, on a map whose chaotic edges are
        bisected to ``quadrature.tolerance`` over its whole range (the draws of wide batches
        reach beyond the cover of the variance grid), with the draws that decide each Monte
        Carlo estimate checked by the kernel: a decisive draw the kernel finds non-chaotic
        is added to the map, its edges bisected again, and every σc computed anew (up to
        ``CHECK_ROUNDS`` times)."""
        tol = self.spec.quadrature.tolerance
        m = self._bisect(m, "sigma_edges", lambda mm: sto.chaotic_flag_candidates(mm, tol, lo, hi))
        self.calls.setdefault("sigma_check", 0)
        self.batch_disagreements = 0
        checked: set[float] = set()
        # the checks need only the Monte Carlo estimates; both methods once, on the final map
        rounds = CHECK_ROUNDS if "monte_carlo" in self.methods else 0
        for _ in range(rounds):
            sigmas = self._batch_estimates(m, lo, hi, ("monte_carlo",))
            intervals = sto.chaotic_intervals(m)
            draws = []
            for (which, k), est in sigmas["monte_carlo"].items():
                mu = float((self.means, self.curve_means)[which][k])
                u = self.batch_uniforms(which, k)
                dist = self.spec.distribution
                draws.append(batch.decisive_draws(intervals, dist, mu, u, self.lower, est.sigma))
            x = np.unique(np.concatenate(draws)) if draws else np.empty(0)
            x = np.array([v for v in x if float(v) not in checked])
            if x.size == 0:
                break
            ev = self.evaluate(x, "sigma_check")
            checked |= {float(v) for v in x}
            # a draw that failed to compute says nothing about the map: left out
            ok = ev.status == st.OK
            wrong = ok & ~ev.chaotic
            if not wrong.any():
                break
            self.batch_disagreements += int(wrong.sum())
            m = self._merge(m, x[ok], ev.take(ok))
            m = self._bisect(
                m, "sigma_edges", lambda mm: sto.chaotic_flag_candidates(mm, tol, lo, hi)
            )
        return m, self._batch_estimates(m, lo, hi)

    def _store_batch_sigmas(self, sigmas: dict, mc, quad, curve: CriticalCurveRecord) -> None:
        """σc → σc², intervals and band into the records (grid means, then the curve)."""
        sizes = (len(self.means), len(self.curve_means))

        def squared(method: str, which: int, part) -> np.ndarray:
            rows = [part(sigmas[method][which, i]) for i in range(sizes[which])]
            arr = np.asarray(rows, dtype=float).reshape(sizes[which], -1 if rows else 1)
            return (arr[:, 0] if arr.shape[1] == 1 else arr) ** 2

        if quad is not None:
            sigma, bounds = (lambda q: (q[0],)), (lambda q: q[1])
            quad.critical_variance = squared("quadrature", 0, sigma)
            quad.critical_variance_ci = squared("quadrature", 0, bounds)
            curve.variance_quadrature = squared("quadrature", 1, sigma)
            curve.variance_quadrature_ci = squared("quadrature", 1, bounds)
        if mc is not None:
            sigma, ci, band = (lambda e: (e.sigma,)), (lambda e: e.interval), (lambda e: e.band)
            mc.critical_variance = squared("monte_carlo", 0, sigma)
            mc.critical_variance_ci = squared("monte_carlo", 0, ci)
            mc.critical_variance_band = squared("monte_carlo", 0, band)
            curve.variance_monte_carlo = squared("monte_carlo", 1, sigma)
            curve.variance_monte_carlo_ci = squared("monte_carlo", 1, ci)
            curve.variance_monte_carlo_band = squared("monte_carlo", 1, band)

    def _record(self, m, lo, hi, mc, quad, curve) -> StochasticRecord:
        cv = self.spec.critical_variance
        batched = cv.criterion == "batch_probability"
        symbol, unit = parameter_labels(self.model, self.spec.parameter)
        status = np.where(np.isfinite(m.lle), st.OK, st.NONFINITE)
        notes = []
        if batched and getattr(self, "batch_disagreements", 0):
            notes.append(
                f"{self.batch_disagreements} draws that decided a Monte Carlo σc were not "
                "chaotic by the kernel where the map said so; they were added to the map and "
                "σc computed again"
            )
        failed = mc.n_failed if mc is not None else 0
        if failed:
            notes.append(
                f"{failed} Monte Carlo draws failed or fell outside the valid range of "
                f"`{self.spec.parameter}`; R, E and STD use the valid draws (n_valid)"
            )
        return StochasticRecord(
            parameter=self.spec.parameter,
            parameter_symbol=symbol,
            parameter_unit=unit,
            lle_unit=f"1/{self.model.time_unit}",
            distribution=self.spec.distribution,
            method=self.spec.method,
            criterion=self.spec.critical_variance.criterion,
            confidence=self.spec.critical_variance.interval_confidence,
            batch_confidence=cv.confidence,
            batch_size=self.batch_size if batched else 0,
            replicates=cv.replicates if batched else 0,
            r_tolerance=self.spec.critical_variance.r_tolerance,
            samples=self.spec.samples,
            seed=self.spec.seed,
            map_range=np.array([lo, hi]),
            kernel_calls=int(sum(self.calls.values())),
            calls_by_phase=dict(self.calls),
            mean=self.means,
            variance=self.variances,
            lle_map=LLEMapRecord(m.values, m.lle, m.motion, m.period, status),
            critical_values=sto.critical_values(m),
            curve=curve,
            monte_carlo=mc,
            quadrature=quad,
            failed_draws=failed,
            notes=notes,
        )


_QUAD_CELL = (
    "uncovered_mass",
    "invalid_mass",
    "map_chaotic_index",
    "map_lle_mean",
    "map_lle_std",
    "chaotic_index",
    "lle_mean",
    "lle_std",
    "ess",
)
_QUAD_CI = ("chaotic_index_ci", "lle_mean_ci", "lle_std_ci")
_DRAW_FIELDS = (("lle", np.nan, float), ("motion", 0, np.int8), ("status", 0, np.int32))


def mc_sigma_max(
    kind: str, lower: float | None, mu: float, u_ext: tuple[float, float], chaotic_x: np.ndarray
) -> float:
    """Upper end of the σ bracket of the Monte Carlo critical σ of one mean.

    The extreme draws b(σ) = F⁻¹(u_min or u_max; μ, σ²) move away from μ as σ grows. The
    bracket ends where one of them first reaches a map point the kernel found chaotic, so
    that the bisection starts from a chaotic end and cannot skip a chaotic window beyond a
    later stable stretch. NaN when no chaotic map point lies on the side a draw moves to, or
    when the lower draw would leave the parameter's range first.
    """
    above, below = chaotic_x[chaotic_x > mu], chaotic_x[chaotic_x < mu]
    candidates = []
    if kind == "truncated_normal":
        for targets, u, pick in ((above, u_ext[1], np.min), (below, u_ext[0], np.max)):
            if targets.size:
                s = _sigma_reaching(kind, lower, mu, u, float(pick(targets)))
                if np.isfinite(s):
                    candidates.append(s)
        return min(candidates) if candidates else float("nan")
    unit = sto.Distribution(kind, 0.0, 1.0, None)
    z_lo, z_hi = (float(z) for z in unit.ppf(np.array(u_ext)))
    if above.size and z_hi > 0:
        candidates.append((above.min() - mu) / z_hi)
    if below.size and z_lo < 0:
        candidates.append((mu - below.max()) / -z_lo)
    if not candidates:
        return float("nan")
    sigma_max = min(candidates)
    # the lower extreme draw must stay inside the parameter's range (no negative backlash)
    if lower is not None and z_lo < 0 and mu - sigma_max * -z_lo < lower:
        return float("nan")
    return sigma_max


def _sigma_reaching(kind: str, lower: float | None, mu: float, u: float, target: float) -> float:
    """Smallest σ at which the draw F⁻¹(u; μ, σ²) reaches ``target`` (NaN if it never does
    up to σ = 1e3 |target − μ|); for distributions without a closed form (truncated normal)."""

    def gap(sigma: float) -> float:
        b = float(sto.Distribution(kind, mu, sigma * sigma, lower).ppf(np.array(u)))
        return (b - target) if target > mu else (target - b)

    scale = abs(target - mu)
    grid = scale * np.geomspace(1e-6, 1e3, 200)
    prev = 0.0
    for s in grid:
        if gap(float(s)) >= 0:
            if prev == 0.0:
                return float(s)
            return float(optimize.brentq(gap, prev, float(s), xtol=1e-14 * s))
        prev = float(s)
    return float("nan")
