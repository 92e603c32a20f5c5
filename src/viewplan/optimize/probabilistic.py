"""Probabilistic recursive search (paper section 5): the generic loop and its Delaunay form.

:class:`RegionSearch` owns what every region structure shares: the subjective variation
model (:class:`~viewplan.optimize.models.VariationModel`), the lazily re-ranked priority
queue of regions keyed by expected gain, pruning, the ``gain_tol`` stopping rule and an
optional bounded local polish. :class:`DelaunaySearch` (``"probabilistic"``) makes the
regions the simplices of a Delaunay triangulation of the samples, as in the paper;
:mod:`viewplan.optimize.tree` makes them boxes of a 2^d-tree.

Everything runs in unit-cube coordinates (each box side scaled to 1).
"""

from __future__ import annotations

import math
from typing import Any, cast

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.optimize import region_kernels
from viewplan.optimize.api import Optimizer, Status
from viewplan.optimize.delaunay import DelaunayTriangulation
from viewplan.optimize.models import VariationModel
from viewplan.optimize.polish import Polish
from viewplan.optimize.region_queue import EMPTY, FOUND, RegionQueue

# what the compiled gains take after the simplices' geometry (DelaunaySearch._model_arguments)
ModelArguments = tuple[np.ndarray, float, float, float, float, float, int]
FLAT_CONDITION = 1e8  # edge matrices with a larger condition number count as flat
PRUNE_FRACTION = 1e-3  # regions whose gain < this * gain_tol * F are dropped from the queue
HEAP_COMPACT_MIN = 4096  # the queue is never compacted below this many entries
BATCH_LOOKAHEAD = 8  # ask(n) looks among the 8 n best regions for n untouching ones
BATCH_RULES = ("believer", "liar", "best", "spread")  # how ask(n) picks n > 1 candidates


class RegionSearch(Optimizer):
    """Base of the region-refining searches: model, lazy queue, stopping rule.

    A subclass keeps regions with integer ids and implements :meth:`_region_inputs`
    (interpolant and distance at each region's candidate), :meth:`_alive_regions`,
    :meth:`_rows_of` and :meth:`_owner` (where the queue finds each region alive); it
    calls :meth:`_observe` with every new value, :meth:`_enqueue` with new regions and
    :meth:`_best_regions` to choose the ones to refine.

    Common options
    --------------
    nu : volatility index of ``mu = F (dx / L)^nu`` (default 0.5). On ranks a smooth
        function looks cusp-like near its minima (ranks stretch the lowest values), and
        the fractional index the paper suggests for such functions measured best
        (benchmarks/results/tuning.md; docs/algorithm.md).
    density : ``"linexp"`` (the paper's, default), ``"exponential"`` or ``"gaussian"``.
    f_min : lower bound on f; ``None`` (default) means 0 while all values are >= 0 (the
        paper's nonnegative badness) and no bound once a negative value is seen; ``-inf``
        for none.
    gain_tol : stop when the largest expected gain <= gain_tol * F (default 0: only when no
        region can gain at all; the model's gains can be tiny long before the search is
        done, e.g. ~1e-80 F on Shubert's function, so a positive tolerance trades
        thoroughness for a 'diminishing returns' stop).
    F, L : fixed function (model units) and length (unit-cube) scales; default
        estimated / diameter.
    transform : values as the model sees them, ``"rank"`` (default: their empirical
        distribution function) or ``"cap"`` (raw, clipped); see
        :class:`~viewplan.optimize.models.VariationModel`.
    margin : gains count only below ``f_best - margin * F`` (default 0.1; see
        :class:`~viewplan.optimize.models.VariationModel`).
    polish : hybridise with a local search (default True): a
        :class:`~viewplan.optimize.polish.Polish` refines the best region-search sample
        once it has stalled. Polish evaluations go through the same ask/tell (they count
        in nfev and history) but stay out of the region structure and the model:
        expected gains are measured against the best region-search sample, so a deep
        polished minimum does not stop the global search from finding better basins.
    polish_patience, polish_evals, polish_method : the polish's ``patience``,
        ``evals`` and ``method`` (default ``"bfgs+neldermead"``); see
        :class:`~viewplan.optimize.polish.Polish`.
    Huge values (e.g. infeasible poses scoring 1e4, or inf) take the top rank, or with
    ``transform="cap"`` are clipped to a robust cap, for the model only. Regions
    whose gain is <= ``PRUNE_FRACTION * gain_tol * F`` leave the queue (their gain can
    only fall until the model moves; a model refresh re-scores every region).
    """

    # per-region arithmetic by the compiled kernels of viewplan.optimize.region_kernels;
    # False: by the numpy reference functions (the same numbers to rounding)
    compiled = True

    def _configure(
        self,
        *,
        nu: float = 0.5,
        density: str = "linexp",
        f_min: float | None = None,
        gain_tol: float = 0.0,
        F: float | None = None,
        L: float | None = None,
        transform: str = "rank",
        margin: float = 0.1,
        polish: bool = True,
        polish_patience: Any = None,
        polish_evals: Any = None,
        polish_method: str = "bfgs+neldermead",
        **rest: Any,
    ) -> None:
        self.model = VariationModel(
            self.dim,
            nu=nu,
            density=density,
            f_min=f_min,
            F=F,
            L=L,
            transform=transform,
            margin=margin,
        )
        if not (math.isfinite(float(gain_tol)) and float(gain_tol) >= 0):
            raise ViewplanValueError(f"option gain_tol must be a number >= 0, got {gain_tol!r}")
        self.gain_tol = float(gain_tol)
        self._queue = RegionQueue()  # regions by expected gain, see region_queue
        self._compact_at = HEAP_COMPACT_MIN  # queue length that triggers dropping dead regions
        self._stamp = 0  # bumped whenever the reference best falls or the model moves
        self._stamped_best = math.inf
        self._next_check = 0
        self._observed: list[float] = []
        self.max_gain = math.inf
        self.rescorings = 0
        self.polisher = (
            Polish(
                self.bounds,
                self.rng,
                method=polish_method,
                patience=polish_patience,
                evals=polish_evals,
            )
            if polish
            else None
        )
        self._region_best, self._region_best_x = math.inf, None  # best region-search sample
        self._vertex_f = np.zeros(0)  # vertex values, by vertex id (set by the structure)
        self._vertex_m = np.zeros(0)  # the same as the model sees them ...
        self._m_count = 0  # ... valid for the first _m_count vertices (until the model moves)
        self._reference_key: tuple[int, float] | None = None  # (stamp, best) of _reference
        self._reference = (math.inf, -math.inf)
        self._configure_structure(**rest)

    # -- what a region structure writes ----------------------------------------
    def _configure_structure(self, **options: Any) -> None:
        """Take the structure's own options; pass the rest on (unknown ones raise)."""
        super()._configure(**options)

    def _region_inputs(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(f_lin, dx) at the candidates of regions ``ids`` (m,), model values used."""
        raise NotImplementedError

    def _alive_regions(self) -> np.ndarray:
        raise NotImplementedError

    def _region_count(self) -> int:
        """How many regions :meth:`_alive_regions` lists (for :meth:`diagnostics`, read
        after every batch: a subclass that counts them in O(1) overrides this)."""
        return int(self._alive_regions().size)

    def _model_data(self) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
        """(values, neighbours) a model refresh sees: every observed value, no
        neighbour pairs (see :meth:`VariationModel.refresh`)."""
        return np.asarray(self._observed), None

    def _rows_of(self, ids: np.ndarray) -> np.ndarray:
        """(m,) int64, where the structure keeps alive regions ``ids`` (m,) int64."""
        raise NotImplementedError

    def _owner(self) -> np.ndarray:
        """(rows,) int64: the region kept at each row, -1 where none (a region is alive
        while ``_owner()[row] == region``); valid until the structure changes."""
        raise NotImplementedError

    def _ask_regions(self, n: int) -> np.ndarray | tuple[np.ndarray, list[Any]]:
        raise NotImplementedError

    def _tell_regions(self, xs: np.ndarray, fs: np.ndarray, tags: list[Any]) -> None:
        raise NotImplementedError

    # -- ask / tell with the optional local polish ----------------------------------
    def _ask(self, n: int) -> np.ndarray | tuple[np.ndarray, list[Any]]:
        if self.polisher is not None and self.polisher.active:
            points, tags = self.polisher.ask(n)
            return points, [("polish", tag) for tag in tags]
        return self._ask_regions(n)

    def _tell(self, xs: np.ndarray, fs: np.ndarray, tags: list[Any]) -> None:
        polished = [isinstance(t, tuple) and t[0] == "polish" for t in tags]
        if any(polished):
            stage_tags = [t[1] for t, p in zip(tags, polished, strict=True) if p]
            if all(polished):
                cast(Polish, self.polisher).tell(xs, fs, stage_tags)
                return
            mask = np.array(polished, dtype=bool)
            cast(Polish, self.polisher).tell(xs[mask], fs[mask], stage_tags)
            xs, fs = xs[~mask], fs[~mask]
            tags = [t for t, p in zip(tags, polished, strict=True) if not p]
        values = fs.tolist()
        lowest = min(values)
        if lowest < self._region_best:  # the first lowest, as np.argmin
            self._region_best, self._region_best_x = lowest, xs[values.index(lowest)].copy()
        self._tell_regions(xs, fs, tags)
        if self.polisher is not None and not self.polisher.active:
            converged = self.finished is not None
            self.polisher.observe(
                len(fs), self._region_best, self._region_best_x, self.model.spread, converged
            )
            if self.polisher.active:
                self.finished = None  # the search goes on after the polish

    # -- model and queue --------------------------------------------------------
    def _gains(self, ids: np.ndarray) -> np.ndarray:
        """Expected gains (m,) of regions ``ids`` (m,). The subclasses' compiled paths
        (``DelaunaySearch._pop_top`` and ``_queue_new``, ``TreeSearch._enqueue``) score
        without calling this: an override must replace them too."""
        f_lin, dx = self._region_inputs(ids)
        return self.model.gain(f_lin, dx, self._region_best)

    def _compiled_density(self) -> int | None:
        """The model's density code for :mod:`region_kernels`, None for the numpy path."""
        return region_kernels.DENSITY_CODES.get(self.model.density) if self.compiled else None

    def _vertex_values(self, n: int) -> np.ndarray:
        """Model values of the first ``n`` vertices (``_vertex_f``), kept until the model
        moves, so a new sample costs one :meth:`VariationModel.model_values` call."""
        self._reserve_vertex_values(n)
        if self._m_count < n:
            start = self._m_count
            self.model.model_values(self._vertex_f[start:n], out=self._vertex_m[start:n])
            self._m_count = n
        return self._vertex_m

    def _reserve_vertex_values(self, n: int) -> None:
        """Room in ``_vertex_m`` for the model values of ``n`` vertices (a new, longer
        array is empty: none valid)."""
        if len(self._vertex_m) < n:
            self._vertex_m = np.zeros(len(self._vertex_f))
            self._m_count = 0

    def _gain_reference(self) -> tuple[float, float]:
        """:meth:`VariationModel.reference` at the best region-search value, kept while
        neither it nor the model moves."""
        key = (self._stamp, self._region_best)
        if key != self._reference_key:
            self._reference = self.model.reference(self._region_best)
            self._reference_key = key
        return self._reference

    def _prune_level(self) -> float:
        return PRUNE_FRACTION * self.gain_tol * self.model.F

    def _enqueue(self, ids: Any, rows: np.ndarray | None = None) -> None:
        """Score alive regions ``ids`` (kept at ``rows``, if known) and push those that
        can still matter."""
        if not len(ids):
            return
        ids = np.asarray(ids, dtype=np.int64)
        gains = self._gains(ids)
        rows = self._rows_of(ids) if rows is None else rows
        self._queue.push(gains, ids, rows, self._stamp, self._prune_level())
        self._compact_if_due()

    def _compact_if_due(self) -> None:
        """:meth:`_compact_heap` once the queue has grown past its threshold."""
        if len(self._queue) > self._compact_at:
            self._compact_heap()

    def _compact_heap(self) -> None:
        """Drop the entries of regions that have been subdivided since they were queued
        (their keys stay valid upper bounds for the live ones), so the queue follows the
        live regions, not every region ever made; amortised O(1) per push."""
        self._queue.compact(self._owner())
        self._compacted(len(self._queue))

    def _compacted(self, length: int) -> None:
        """Set the next compaction's threshold after one that left ``length`` entries."""
        self._compact_at = max(HEAP_COMPACT_MIN, 2 * length)

    def _rescore_all(self) -> None:
        """Rebuild the queue from every alive region (after a model refresh)."""
        self._m_count = 0  # the model moved: its view of every vertex value with it
        self.rescorings += 1
        self._stamp += 1
        self._queue.clear()
        self._enqueue(self._alive_regions())

    def _observe(self, fs: np.ndarray) -> bool:
        """Record new values; True if the model moved and everything was re-scored.

        The model is re-estimated when the sample count has grown by 1/32 since the last
        check (so O(n) checks of O(n) each in all), at once when a value undercuts
        ``f_min``; it moves (and everything is re-scored) only when
        :meth:`VariationModel.refresh` says so.
        """
        return self._refresh_model() if self._note_values(fs) else False

    def _note_values(self, fs: np.ndarray) -> bool:
        """Record new values (the first half of :meth:`_observe`); True if a model
        refresh is due now."""
        values = fs.tolist()
        self._observed.extend(values)
        n = len(self._observed)
        if self._region_best < self._stamped_best:  # every stored key is an upper bound now
            self._stamped_best = self._region_best
            self._stamp += 1
        if n < self._next_check and not min(values) < self.model.f_min:
            return False
        self._next_check = n + max(1, n // 32)
        return True

    def _refresh_model(self) -> bool:
        """Re-estimate the model (the second half of :meth:`_observe`); True if it moved
        and everything was re-scored."""
        if self.model.refresh(*self._model_data()):
            self._rescore_all()
            return True
        return False

    def _pop_top(self, take: bool = True) -> tuple[float, int, int] | None:
        """(gain, region, row) of the region of largest exact current gain, popped
        unless ``take`` is False, or None if nothing can matter.

        Keys are upper bounds (gains only fall as the reference best falls); entries
        computed since it last changed are exact. Stale entries at the head are re-scored
        in small batches until the head is exact; it is then the true best (the choice a
        recomputation of every key would make).
        """
        prune = self._prune_level()
        owner = self._owner()
        while True:
            status, gain, region, row = self._queue.head(owner, self._stamp, take)
            if status == FOUND:
                return gain, region, row
            if status == EMPTY:
                return None
            stale = self._queue.stale[:region]
            ids, rows = stale[:, 0].copy(), stale[:, 1].copy()
            self._queue.push(self._gains(ids), ids, rows, self._stamp, prune)

    def _best_regions(self, n: int) -> list[tuple[int, int]]:
        """Pop the up-to-``n`` regions of largest exact expected gain, best first, none
        touching another (:meth:`_touches`; by default nothing touches), as (region,
        row) pairs: a batch can spread over n neighbourhoods instead of n simplices
        round one vertex. Regions passed over go back to the queue; when fewer than
        ``n`` untouching ones are found among the ``BATCH_LOOKAHEAD * n`` best, the best
        passed-over ones fill the batch."""
        chosen: list[tuple[int, int]] = []
        passed: list[tuple[float, int, int]] = []
        while len(chosen) < n and len(chosen) + len(passed) < BATCH_LOOKAHEAD * n:
            top = self._pop_top()
            if top is None:
                break
            if not chosen:
                self.max_gain = top[0]
            if chosen and self._touches(top[1], [region for region, _ in chosen]):
                passed.append(top)
            else:
                chosen.append((top[1], top[2]))
        filling = passed[: n - len(chosen)]
        chosen.extend((region, row) for _, region, row in filling)
        back = passed[len(filling) :]
        if back:
            gains, regions, rows = (np.array(column) for column in zip(*back, strict=True))
            self._queue.push(gains, regions, rows, self._stamp, -np.inf)
        return chosen

    def _touches(self, region: int, chosen: list[int]) -> bool:
        """Whether ``region`` would refine the neighbourhood of one of the ``chosen`` (a
        structure that cannot tell: never)."""
        return False

    def _check_converged(self) -> None:
        top = self._pop_top(take=False)
        self.max_gain = 0.0 if top is None else top[0]
        threshold = self.gain_tol * self.model.F
        # With gain_tol = 0 only a function without variation (F = 0) converges; zero
        # gains elsewhere (underflow, a reference at f_min) refine the largest regions.
        if self.max_gain <= threshold and (self.gain_tol > 0.0 or self.model.F == 0.0):
            self.finish(
                Status.CONVERGED,
                f"largest expected gain {self.max_gain:.3g} <= gain_tol * F = {threshold:.3g}",
            )

    def diagnostics(self) -> dict[str, Any]:
        return {
            "max_gain": self.max_gain,
            "regions": self._region_count(),
            "queued": len(self._queue),
            "F": self.model.F,
            "cap": self.model.cap,
            "f_min": self.model.f_min,
            "rescorings": self.rescorings,
            "polishes": 0 if self.polisher is None else self.polisher.count,
        }


class DelaunaySearch(RegionSearch):
    """The paper's probabilistic recursive search over a Delaunay triangulation.

    Regions are the simplices of the Delaunay triangulation of all samples. A simplex's
    candidate is its circumcentre when that lies inside it (``dx`` = circumradius), else
    the midpoint of its longest edge (``dx`` = distance to the nearest vertex); ``f_lin``
    is the linear interpolant of the vertex values there. The search starts from the
    2^d box corners plus the box centre (the corners are co-spherical, so every corner
    simplex would propose the centre first anyway) and repeatedly inserts the candidate
    of the simplex of largest expected gain. ``ask(n)`` returns the candidates of the
    ``n`` best distinct simplices chosen one at a time, each inserted at once as a
    pending vertex with a fantasised value (``batch_rule``). Until the initial design is
    told, ``ask`` repeats its untold points; after convergence (empty queue) it proposes
    uniform ``rng`` points.

    Options
    -------
    nu, density, f_min, gain_tol, F, L, polish, polish_patience, polish_evals : see
        :class:`RegionSearch`.
    jitter : candidates move by up to ``jitter * dx`` (uniform ``rng``, within their box
        face) so that insertions avoid exactly co-spherical sets (default 1e-3; 0: off).
    batch_rule : how ``ask(n)`` chooses n > 1 candidates. ``"believer"`` (default) and
        ``"liar"``: one at a time, each chosen candidate inserted at once into the
        triangulation as a pending vertex with a fantasised value (the kriging believer
        / constant liar of batch Bayesian optimisation): the interpolant of its
        simplex's values there, or their worst. The next candidate then comes from a
        triangulation that already holds it, so the batch is what a sequential search
        would ask if the fantasies came true. The true value replaces the fantasy on
        ``tell`` (the Delaunay triangulation does not depend on the values).
        ``"best"``: the candidates of the n simplices of largest gain; ``"spread"``: the
        same, passing over a simplex whose candidate lies within ``dx`` of one already
        chosen (or that one's within its own). On the Jones set at n = 8 believer
        needed 0.48x the evaluations of best to reach 1 % (geometric mean), spread 1.6x
        (benchmarks/results/batch_loss.md).
    """

    max_dim = 6
    dim_reason = "the Delaunay triangulation of the box starts from d! simplices"
    asks_in_box = True  # candidates and polish points come clipped to the box

    def _configure_structure(
        self, *, jitter: float = 1e-3, batch_rule: str = "believer", **options: Any
    ) -> None:
        super()._configure_structure(**options)
        if not (math.isfinite(float(jitter)) and 0.0 <= float(jitter) < 0.5):
            raise ViewplanValueError(f"option jitter must lie in [0, 0.5), got {jitter!r}")
        if batch_rule not in BATCH_RULES:
            raise ViewplanValueError(
                f"option batch_rule must be one of {BATCH_RULES}, got {batch_rule!r}"
            )
        self.jitter = float(jitter)
        self.batch_rule = batch_rule
        self._fantasised: set[int] = set()  # pending vertices: asked, value fantasised
        d = self.dim
        self.tri = DelaunayTriangulation(np.zeros(d), np.ones(d))
        n_corners = 2**d
        self._design = np.vstack([self.tri.points[:n_corners], np.full((1, d), 0.5)])
        self._design_told = np.zeros(len(self._design), dtype=bool)
        self._vertex_f = np.full(n_corners, np.nan)
        self._ready = False
        self._set_aside: list[tuple[int, int]] = []  # (id, row) of simplices handed out
        self._peeked: tuple[float, int, int] | None = None  # see _pop_top
        self._compiled_key: tuple[int, float] | None = None  # see _compiled_model
        self._compiled_state: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
        capacity = 64 * n_corners
        self._sx_verts = np.zeros((capacity, d + 1), dtype=int)
        self._sx_weights = np.zeros((capacity, d + 1))
        self._sx_dx = np.zeros(capacity)
        self._sx_cand = np.zeros((capacity, d))

    # -- region structure -------------------------------------------------------
    def _alive_regions(self) -> np.ndarray:
        return (
            np.asarray(self.tri.alive_simplices(), dtype=int) if self._ready else np.zeros(0, int)
        )

    def _region_count(self) -> int:
        return self.tri.n_simplices if self._ready else 0

    def _rows_of(self, ids: np.ndarray) -> np.ndarray:
        return self.tri.rows_of(ids)

    def _owner(self) -> np.ndarray:
        return self.tri.row_ids

    def _gains(self, ids: np.ndarray) -> np.ndarray:
        """Expected gains of regions ``ids``. A simplex with censored vertices (on the
        plateau) and an interpolated share ``p`` of ordinary ones at its candidate
        takes the mixture ``p G(f_ordinary) + (1 - p) G(f_lin)``: its candidate is
        ordinary with probability ``p``, around ``f_ordinary``, the interpolant with
        each censored vertex standing in at ``f_near + (dx / L)^nu (f_mean - f_near)``
        (``f_near`` the interpolant of the ordinary vertices alone, ``f_mean`` the
        plain mean of their values); else around ``f_lin`` (the censored vertices at
        the worst ordinary value, the plateau's soft slope unknown). So a minimum on the
        edge of the plateau is not hidden behind the censored values: short edges
        across it are bisected as if their far end were like the near one, while the
        midpoint of a long edge from the best vertex to a censored one is not expected
        to be as good as the best (docs/algorithm.md)."""
        code = self._compiled_density()
        rows = self.tri.rows_of(ids)
        if code is None:
            out = super()._gains(ids)
        else:
            out = np.empty(len(rows))
            region_kernels.simplex_gains(
                rows, self._sx_verts, self._sx_weights, self._sx_dx,
                *self._model_arguments(code), out,
            )  # fmt: skip
        if math.isfinite(self.model.plateau):
            self._mix_censored(rows, out)
        return out

    def _unmixed_code(self) -> int | None:
        """:meth:`_compiled_density` where no vertex can be censored (no plateau), so
        the compiled gains are the whole score: the fast paths' condition."""
        return None if math.isfinite(self.model.plateau) else self._compiled_density()

    def _model_arguments(self, code: int) -> ModelArguments:
        """The compiled gains' model arguments after the simplices' geometry: the
        vertices' model values, F, L, nu, the reference level, f_min and ``code``."""
        reference, f_min = self._gain_reference()
        model = self.model
        values = self._vertex_values(self.tri.n_points)
        return values, model.F, model.L, model.nu, reference, f_min, code

    def _pop_top(self, take: bool = True) -> tuple[float, int, int] | None:
        """:meth:`RegionSearch._pop_top`, in one compiled call
        (:func:`region_kernels.best_simplex`) where the gains need neither numpy nor
        the censored mixture. The top that the last peek (``take`` False, or the one of
        :meth:`_queue_new`) found is handed back, and popped, without reading the queue
        again; a tell forgets it."""
        peeked, self._peeked = self._peeked, None
        if peeked is not None:
            if take:
                self._queue.pop()
            else:
                self._peeked = peeked
            return peeked
        code = self._unmixed_code()
        if code is None:
            top = super()._pop_top(take)
        else:
            queue = self._queue
            keys, ints = queue.reserve(0)
            status, queue.size, gain, region, row = region_kernels.best_simplex(
                keys, ints, queue.size, self.tri.row_ids, self._stamp, take, queue.stale,
                self._prune_level(), self._sx_verts, self._sx_weights, self._sx_dx,
                *self._model_arguments(code),
            )  # fmt: skip
            top = None if status == EMPTY else (gain, region, row)
        if not take:
            self._peeked = top
        return top

    def _mix_censored(self, rows: np.ndarray, gains: np.ndarray) -> None:
        """Turn ``gains`` (m,) of the simplices in storage ``rows`` that have censored
        vertices into the mixture of :meth:`_gains`, in place."""
        verts = self._sx_verts[rows]
        ordinary = self._vertex_f[verts] < self.model.plateau
        weights = self._sx_weights[rows]
        p = np.einsum("ij,ij->i", weights, ordinary)
        mixed = (p > 0.0) & ~ordinary.all(axis=1)
        if not mixed.any():
            return
        values = self._vertex_values(self.tri.n_points)[verts[mixed]]
        ordinary, dx, share = ordinary[mixed], self._sx_dx[rows[mixed]], p[mixed]
        f_mean = np.einsum("ij,ij->i", ordinary, values) / ordinary.sum(axis=1)
        f_near = np.einsum("ij,ij->i", weights[mixed] * ordinary, values) / share
        stand_in = f_near + (dx / self.model.L) ** self.model.nu * (f_mean - f_near)
        f_ordinary = share * f_near + (1.0 - share) * stand_in  # in the ordinary range
        ordinary_gain = self.model.gain(f_ordinary, dx, self._region_best)
        gains[mixed] = p[mixed] * ordinary_gain + (1.0 - p[mixed]) * gains[mixed]

    def _touches(self, region: int, chosen: list[int]) -> bool:
        """With ``batch_rule="spread"``: whether the candidate of ``region`` lies within the ``dx``
        (the distance to the nearest vertex) of one of the ``chosen`` candidates, or
        theirs within its own: the two samples would refine the same neighbourhood."""
        if self.batch_rule != "spread":
            return False
        rows = self.tri.rows_of(np.asarray([region, *chosen], dtype=int))
        apart = np.linalg.norm(self._sx_cand[rows[1:]] - self._sx_cand[rows[0]], axis=1)
        return bool(np.any(apart < np.maximum(self._sx_dx[rows[1:]], self._sx_dx[rows[0]])))

    def _model_data(self) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
        """The vertices' values and the triangulation's edges (pairs of vertex ids,
        unit-cube lengths), from which the model estimates its function scale."""
        pairs = self.tri.edges()  # each edge once
        n = self.tri.n_points
        lengths = np.empty(len(pairs))
        region_kernels.edge_lengths(self.tri.points, pairs, lengths)
        values = self._vertex_f[:n]
        if not self._fantasised:
            return values, (pairs, lengths)
        known = np.ones(n, dtype=bool)  # the model sees observed values only
        known[list(self._fantasised)] = False
        kept = known[pairs].all(axis=1)
        renumber = np.cumsum(known) - 1
        return values[known], (renumber[pairs[kept]], lengths[kept])

    def _region_inputs(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rows = self.tri.rows_of(ids)
        values = self.model.model_values(self._vertex_f[self._sx_verts[rows]])
        f_lin = np.einsum("ij,ij->i", self._sx_weights[rows], values)
        return np.clip(f_lin, values.min(axis=1), values.max(axis=1)), self._sx_dx[rows]

    def _add_geometry(self, rows: np.ndarray) -> None:
        """Candidate, interpolation weights and ``dx`` of the new simplices at storage
        ``rows`` (int64), kept by row (recycled with the simplex), so that memory follows
        the alive simplices, not every simplex ever created."""
        if rows.size == 0:
            return
        self._reserve_geometry()
        if self.compiled:
            region_kernels.simplex_geometry(
                self.tri.points, self.tri.row_vertices, rows, FLAT_CONDITION,
                self._sx_verts, self._sx_weights, self._sx_dx, self._sx_cand,
            )  # fmt: skip
            return
        verts = self.tri.row_vertices[rows].astype(np.int64)
        cand, weights, dx = simplex_candidates(self.tri.points[verts])
        self._sx_verts[rows], self._sx_weights[rows] = verts, weights
        self._sx_dx[rows], self._sx_cand[rows] = dx, cand

    def _reserve_geometry(self) -> None:
        """Grow the per-row arrays of :meth:`_add_geometry` to every storage row."""
        if self.tri.n_rows > len(self._sx_dx):
            grow = max(2 * len(self._sx_dx), self.tri.n_rows)
            for name in ("_sx_verts", "_sx_weights", "_sx_dx", "_sx_cand"):
                old = getattr(self, name)
                new = np.zeros((grow, *old.shape[1:]), dtype=old.dtype)
                new[: len(old)] = old
                setattr(self, name, new)

    def _queue_new(self, ids: np.ndarray, rows: np.ndarray, n_created: int) -> bool:
        """What a tell does with simplices ``ids`` (int64, at storage ``rows``; the first
        ``n_created`` new, the rest handed out) when no model refresh is due: the new
        vertices' model values, the alive simplices' geometry (the new ones), gains and
        queue pushes, the compaction if due and the peek at the head (kept for
        :meth:`_pop_top`), in one compiled call
        (:func:`region_kernels.queue_new_simplices`), with the numbers of
        :meth:`_vertex_values`, :meth:`_add_geometry`, :meth:`_enqueue` and
        ``_pop_top(take=False)``. False, doing nothing, where the gains take numpy or
        the censored mixture."""
        state = self._compiled_model()
        if state is None:
            return False
        self._reserve_geometry()
        self._reserve_vertex_values(self.tri.n_points)
        queue = self._queue
        keys, ints = queue.reserve(len(ids))
        queue.size, compacted, self._m_count, status, gain, region, row = (
            region_kernels.queue_new_simplices(
                self.tri.points, self.tri.row_vertices, self.tri.row_ids, ids, rows, n_created,
                self._sx_verts, self._sx_weights, self._sx_dx, self._sx_cand, self._vertex_f,
                self._vertex_m, self._m_count, self.tri.n_points, *state, keys, ints,
                queue.size, self._compact_at, queue.stale,
            )
        )  # fmt: skip
        if compacted >= 0:
            self._compacted(compacted)
        self._peeked = None if status == EMPTY else (gain, region, row)
        return True

    def _compiled_model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """The model's arguments of :func:`region_kernels.queue_new_simplices`: the rank
        levels (distinct, padded mean ranks), ``params`` and ``codes``, kept while
        neither the stamp nor the best region-search value moves (the model moves only
        with the stamp); None where :meth:`_unmixed_code` is."""
        key = (self._stamp, self._region_best)
        if key != self._compiled_key:
            code = self._unmixed_code()
            if code is None:
                return None
            reference, f_min = self._gain_reference()
            model, table = self.model, self.model.rank_table
            params = np.array([
                model.F, model.L, model.nu, reference, f_min, self._prune_level(), model.cap,
                FLAT_CONDITION,
            ])  # fmt: skip  # in the order of region_kernels.PARAM_F ... PARAM_FLAT
            transform = region_kernels.RANKS if model.transform == "rank" else region_kernels.CAPPED
            codes = np.array([code, transform, self._stamp], dtype=np.int64)
            self._compiled_state = (table.distinct, table.padded, params, codes)
            self._compiled_key = key
        return self._compiled_state

    # -- ask / tell -------------------------------------------------------------
    def _hand_out(self, units: np.ndarray, tags: list[Any]) -> tuple[np.ndarray, list[Any]]:
        """Box points (k, d) for unit points ``units`` (k, d), each tagged with its
        source: ``("design", index)``, ``("simplex", sid, row)`` or None (a random point)."""
        return self.to_box(units).clip(self.bounds[:, 0], self.bounds[:, 1]), tags

    def _jittered(self, points: np.ndarray, dx: np.ndarray) -> np.ndarray:
        """Unit points (k, d) moved by up to ``jitter * dx`` (k,) off exact co-sphericity;
        points on box faces stay on them."""
        if not self.jitter:
            return points
        interior = (points > 0.0) & (points < 1.0)
        shake = self.rng.uniform(-1.0, 1.0, points.shape) * interior
        return (points + self.jitter * dx[:, None] * shake).clip(0.0, 1.0)

    def _ask_regions(self, n: int) -> tuple[np.ndarray, list[Any]]:
        if not self._ready:
            pending = np.flatnonzero(~self._design_told)[:n]
            return self._hand_out(self._design[pending], [("design", i) for i in pending])
        if n > 1 and self.batch_rule in ("believer", "liar"):
            return self._ask_fantasised(n)
        if n == 1:  # _best_regions(1), without its batch bookkeeping
            top = self._pop_top()
            if top is not None:
                self.max_gain, sid, row = top
                self._set_aside.append((sid, row))  # re-queued on tell if it survives it
                return self._candidates([sid], [row])
            best = []
        else:
            best = self._best_regions(n)
        self._set_aside.extend(best)  # re-queued on tell if they survive it
        kept: list[int] = []
        kept_sids: list[int] = []
        for sid, row in best:
            if all(np.max(np.abs(self._sx_cand[row] - self._sx_cand[k])) > 1e-12 for k in kept):
                kept.append(row)
                kept_sids.append(sid)
        if not kept and self._ready:  # no gain anywhere: refine the largest simplices
            alive = self.tri.alive_simplices()
            rows = self.tri.rows_of(alive)
            order = np.argsort(-self._sx_dx[rows], kind="stable")[:n]
            kept, kept_sids = list(rows[order]), list(np.asarray(alive)[order])
        if not kept:
            return self._hand_out(self.rng.random((1, self.dim)), [None])
        return self._candidates(kept_sids, kept)

    def _candidates(self, sids: list[int], rows: list[int]) -> tuple[np.ndarray, list[Any]]:
        """Box points (k, d) to sample for simplices ``sids`` (k,) at storage ``rows``:
        their candidates jittered off exact co-sphericity (points on box faces stay on
        them), tagged ``("simplex", sid, row)``."""
        shape = (len(rows), self.dim)
        # shaken by rng.uniform(-1.0, 1.0)'s numbers, without its per-call argument checks
        uniform = self.rng.random(shape) if self.jitter else np.full(shape, 0.5)
        box = region_kernels.jittered_candidates(
            self._sx_cand, self._sx_dx, np.array(rows, dtype=np.int64), self.jitter, uniform,
            self.bounds,
        )  # fmt: skip
        return box, [("simplex", s, r) for s, r in zip(sids, rows, strict=True)]

    def _ask_fantasised(self, n: int) -> tuple[np.ndarray, list[Any]]:
        """Up to ``n`` candidates, one at a time: the best simplex's candidate is inserted
        at once as a pending vertex with a fantasised value (``batch_rule``), its new
        simplices scored and queued, and the next candidate chosen from there. When no
        simplex has a gain the largest one is refined."""
        units: list[np.ndarray] = []
        tags: list[Any] = []
        for _ in range(2 * n):  # a candidate on an existing vertex is passed over
            if len(units) == n:
                break
            top = self._pop_top()
            if top is None:
                alive = self.tri.alive_simplices()
                sid = int(alive[np.argmax(self._sx_dx[self.tri.rows_of(alive)])])
            else:
                sid = top[1]
                if not units:
                    self.max_gain = top[0]
            row = int(self.tri.rows_of(np.asarray([sid]))[0])
            cand = self._sx_cand[row : row + 1].copy()  # the row is recycled on insertion
            unit = self._jittered(cand, self._sx_dx[row : row + 1])[0]
            values = self._vertex_f[self._sx_verts[row]]
            fantasy = float(values.max())  # the liar's, and the believer's beside inf
            if self.batch_rule == "believer" and math.isfinite(fantasy):
                fantasy = float(np.clip(self._sx_weights[row] @ values, values.min(), fantasy))
            try:
                insertion = self.tri.insert(unit, hint=sid, hint_row=row)
            except ValueError:  # on an existing vertex: nothing to learn there
                self._set_aside.append((sid, row))
                continue
            self._store_vertex(insertion.vertex, fantasy)
            self._fantasised.add(insertion.vertex)
            created = np.asarray(insertion.created, dtype=np.int64)
            self._add_geometry(insertion.created_rows)
            self._enqueue(created, insertion.created_rows)
            units.append(unit)
            tags.append(("fantasy", insertion.vertex))
        return self._hand_out(np.array(units).reshape(-1, self.dim), tags)

    def _tell_simplex(self, xs: np.ndarray, value: float, tag: tuple[str, int, int]) -> bool:
        """The tell of one sample, ``xs`` (1, d) with ``value``, at the candidate of the
        simplex of ``tag`` (``("simplex", id, row)``, the one handed out), when no model
        refresh is due: the insertion, the value and :meth:`_queue_new`'s work in one
        compiled call (:func:`region_kernels.insert_and_queue`), the same steps as the
        loop of :meth:`_tell_regions` and :meth:`_queue_new` (which take over where the
        kernel stops: an insertion off its common case, arrays to grow). False, doing
        nothing, where :meth:`_queue_new` would, or when more than one simplex was
        handed out."""
        state = self._compiled_model()
        if state is None or len(self._set_aside) != 1:
            return False
        n = self.tri.n_points
        self._reserve_vertices(n + 1)
        self._reserve_vertex_values(n + 1)
        self._reserve_geometry()
        ((aside_id, aside_row),) = self._set_aside
        self._set_aside = []
        queue = self._queue
        keys, ints = queue.reserve(0)
        unit = region_kernels.unit_points(xs, self.bounds)[0]
        arguments = self.tri.insertion_arguments(unit, tag[1], tag[2])
        (status, count, vertex, removed, made, queued, queue.size, compacted, self._m_count,
         head, gain, region, row) = cast(Any, region_kernels.insert_and_queue)(
            arguments, value, aside_id, aside_row, self._sx_verts, self._sx_weights,
            self._sx_dx, self._sx_cand, self._vertex_f, self._vertex_m, self._m_count, *state,
            keys, ints, queue.size, self._compact_at, queue.stale,
        )  # fmt: skip
        if queued:  # inserted and queued: the common case
            self.tri.finish_inserted(arguments, made)
            if compacted >= 0:
                self._compacted(compacted)
            self._peeked = None if head == EMPTY else (gain, region, row)
            return True
        try:
            insertion = self.tri.finish_insertion(
                unit, tag[1], arguments, status, count, vertex, removed, made
            )
        except ValueError:  # already a vertex: its value is known
            insertion = None
        created, created_rows = [], []
        if insertion is not None:
            self._store_vertex(insertion.vertex, value)
            created, created_rows = insertion.created, insertion.created_rows.tolist()
        ids = np.array([*created, aside_id], dtype=np.int64)
        rows = np.array([*created_rows, aside_row], dtype=np.int64)
        self._queue_told(ids, rows, len(created), [], False)
        return True

    def _reserve_vertices(self, count: int) -> None:
        """Room in the value array for ``count`` vertices."""
        if count > len(self._vertex_f):
            grown = np.full(max(2 * len(self._vertex_f), count), np.nan)
            grown[: len(self._vertex_f)] = self._vertex_f
            self._vertex_f = grown

    def _store_vertex(self, vertex: int, value: float) -> None:
        """Set the value of vertex ``vertex`` (growing the value array as needed)."""
        self._reserve_vertices(vertex + 1)
        self._vertex_f[vertex] = value
        if vertex < self._m_count:  # the model's view of it, if already taken
            self._vertex_m[vertex] = self.model.model_values(np.array([value]))[0]

    def _settle_fantasies(self, vertices: list[int]) -> np.ndarray:
        """After the true values of fantasised ``vertices`` are stored: their alive
        simplices, to re-score. Their queue keys were worked out from fantasies, so they
        are no longer upper bounds: every key is marked stale."""
        self._fantasised.difference_update(vertices)
        self._stamp += 1
        alive = self.tri.alive_simplices()
        touching = np.isin(self._sx_verts[self.tri.rows_of(alive)], vertices).any(axis=1)
        return np.asarray(alive[touching], dtype=np.int64)

    def _tell_regions(self, xs: np.ndarray, fs: np.ndarray, tags: list[Any]) -> None:
        self._peeked = None  # the queue changes
        due = self._ready and self._note_values(fs)
        simplex = len(tags) == 1 and tags[0] is not None and tags[0][0] == "simplex"
        if simplex and self._ready and not due and self._tell_simplex(xs, float(fs[0]), tags[0]):
            self._check_converged()
            return
        created: list[int] = []
        created_rows: list[int] = []
        settled: list[int] = []
        kind: str | None
        index: Any
        units = region_kernels.unit_points(xs, self.bounds)
        for unit, value, tag in zip(units, fs.tolist(), tags, strict=True):
            kind, index = (None, None) if tag is None else tag[:2]
            if kind == "fantasy":  # already a vertex: the true value replaces the fantasy
                self._store_vertex(index, value)
                settled.append(index)
                continue
            if kind == "design":
                self._design_told[index] = True
                if index < len(self._design) - 1:  # a box corner: already a vertex
                    self._vertex_f[index] = value
                    continue
            try:  # the walk starts at the simplex handed out (id, row), if it is still alive
                insertion = (
                    self.tri.insert(unit, hint=index, hint_row=tag[2])
                    if kind == "simplex"
                    else self.tri.insert(unit)
                )
            except ValueError:  # already a vertex: its value is known
                continue
            self._store_vertex(insertion.vertex, value)
            created.extend(insertion.created)
            created_rows.extend(insertion.created_rows.tolist())
        if not self._ready:
            self._observed.extend(fs.tolist())
            if self._design_told.all():
                self._ready = True
                self._add_geometry(self.tri.rows_of(self.tri.alive_simplices()))
                self.model.refresh(*self._model_data())
                self._rescore_all()
                self._check_converged()
            return
        # the new simplices and those handed out, while alive (a later point of the
        # batch may have removed them), in that order
        ids = np.array(created + [sid for sid, _ in self._set_aside], dtype=np.int64)
        rows = np.array(created_rows + [row for _, row in self._set_aside], dtype=np.int64)
        self._set_aside = []
        self._queue_told(ids, rows, len(created), settled, due)
        self._check_converged()

    def _queue_told(
        self, ids: np.ndarray, rows: np.ndarray, n_created: int, settled: list[int], due: bool
    ) -> None:
        """Geometry, gains and queue pushes of a tell's simplices ``ids`` (int64, at
        storage ``rows``; the first ``n_created`` new, the rest handed out) while alive,
        with the simplices of the ``settled`` fantasies; the model refresh first if
        ``due``."""
        if settled or due or not self._queue_new(ids, rows, n_created):
            alive = self.tri.row_ids[rows] == ids
            ids, rows = ids[alive], rows[alive]
            self._add_geometry(rows[: np.count_nonzero(alive[:n_created])])
            if settled:  # and the simplices of settled fantasies, each once
                extra = self._settle_fantasies(settled)
                ids, first = np.unique(np.concatenate([ids, extra]), return_index=True)
                rows = np.concatenate([rows, self.tri.rows_of(extra)])[first]
            if not (due and self._refresh_model()):
                self._enqueue(ids, rows)


def simplex_candidates(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample candidates of simplices (paper section 5.2).

    Parameters
    ----------
    vertices : (m, d+1, d) float, the simplices' vertex coordinates.

    Returns
    -------
    candidates : (m, d) the circumcentre if inside the simplex, else the midpoint of the
        longest edge (also for flat simplices).
    weights : (m, d+1) barycentric coordinates of the candidates (>= 0, sum 1).
    dx : (m,) distance from each candidate to its nearest vertex.
    """
    m, k, d = vertices.shape
    edges = vertices[:, 1:] - vertices[:, :1]  # (m, d, d), rows v_i - v0
    gram = np.einsum("mik,mjk->mij", edges, edges)
    norms2 = np.einsum("mii->mi", gram)
    lengths2 = np.zeros((m, k, k))  # squared edge lengths, from the Gram matrix
    lengths2[:, 0, 1:] = norms2
    lengths2[:, 1:, 1:] = norms2[:, :, None] + norms2[:, None, :] - 2.0 * gram
    longest = lengths2.reshape(m, -1).argmax(axis=1)
    i, j = np.divmod(longest, k)
    # Flat (or sliver) simplices: the edge matrix is numerically singular. Its condition
    # number bounds the error of the circumcentre solves below, so FLAT_CONDITION keeps
    # them accurate to ~1e-8 relative; those simplices take the longest-edge midpoint.
    singular = np.linalg.svd(edges, compute_uv=False) if m else np.zeros((0, d))
    flat = ~(singular[:, -1] > singular[:, 0] / FLAT_CONDITION)
    # circumcentre c = v0 + x with (v_i - v0) . x = |v_i - v0|^2 / 2, x = edges^T lam
    safe_edges = np.where(flat[:, None, None], np.eye(d), edges)
    offset = np.linalg.solve(safe_edges, 0.5 * norms2[..., None])[..., 0]
    lam = np.linalg.solve(np.swapaxes(safe_edges, 1, 2), offset[..., None])[..., 0]
    bary = np.concatenate([1.0 - lam.sum(axis=1, keepdims=True), lam], axis=1)
    inside = ~flat & np.all(bary >= -1e-12, axis=1)
    rows = np.arange(m)
    mid_weights = np.zeros((m, k))
    mid_weights[rows, i] += 0.5
    mid_weights[rows, j] += 0.5
    midpoints = 0.5 * (vertices[rows, i] + vertices[rows, j])
    candidates = np.where(inside[:, None], vertices[:, 0] + offset, midpoints)
    weights = np.where(inside[:, None], np.clip(bary, 0.0, None), mid_weights)
    weights /= weights.sum(axis=1, keepdims=True)
    dx = np.sqrt(np.min(np.sum((vertices - candidates[:, None]) ** 2, axis=2), axis=1))
    return candidates, weights, dx
