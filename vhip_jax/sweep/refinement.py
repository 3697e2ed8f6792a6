"""Boundary-adaptive refinement: integrate a coarse lattice, split only the boxes whose
corners disagree, infer the outcome of the rest, and audit what was inferred.

This module holds the bookkeeping only (NumPy, no JAX, no files): :class:`Refinement`
says which flat grid indices to integrate next, is told their outcomes, and in the end
gives every state an outcome, integrated or inferred. The sweep (:mod:`.refined_sweep`)
runs each round's states as chunk tasks and journals them, so a resumed sweep replays the
same rounds from the journal.

The rules, for one controller on a grid of shape ``shape``:

- Level 0 integrates the lattice: along each axis with more than one point, every
  ``min(coarse, n - 1)``-th index and the last one.
- A box is the closed set of grid states between two lattice (or split) points along each
  such axis, with ``2^d`` corners. A box whose corners all have one outcome is *uniform*:
  its states get that outcome as *inferred*. Otherwise it is split at its midpoints
  (rounded down) along every axis wider than one step, and the new corners are integrated
  in the next round, down to boxes one grid step wide (all of whose states are corners).
- A state in two uniform boxes of different outcomes (on a shared face) is integrated,
  never inferred. So the inferred map does not depend on the order of the boxes.
- The audit, in rounds: a sample of the states still inferred is integrated (``audit``
  of them, a share when < 1, a count when >= 1; the seed comes from the sweep). Every
  mismatch is recorded, and every state of every smallest uniform box holding a
  mismatched state is integrated in the next round. Rounds stop at one without a
  mismatch, or after ``audit_rounds``.
- Checks that cost no sample, before each audit round and before the end (each where the
  sweep gives what it needs, :class:`RefineChecks`):
  - *closed form*: every inferred state whose inferred balance disagrees with the closed-form
    region the law is compared with is integrated, so that each disagreement has a
    trajectory; where one was inferred wrongly, its smallest uniform boxes are integrated
    next, as for an audit mismatch. The closed form only chooses states to integrate: no
    outcome ever comes from it.
  - *errors followed*: beside every state found wrongly inferred (integrated, with an
    outcome other than a uniform box holding it says: found by a check, the audit or a
    face), every still inferred neighbour (the
    ``3^d`` around it) has its smallest uniform box integrated, round after round until
    no wrong state has an inferred neighbour: a thin feature found anywhere (a band along
    the capture-point line, say) is followed to its ends.
  - *mirror*: on a grid symmetric under ``(x0, xd0) -> (-x0, -xd0)`` (a symmetric foot, a
    mirror-symmetric law), every pair of mirrored states whose outcomes differ with a side
    inferred has every state of the smallest uniform boxes holding its inferred side(s)
    integrated, round after round until no such pair is left. Pairs off with both sides
    integrated stay (the integration's, counted by ``compare --mirror``).
- *Lines near ``x0 = 0``* (a point foot, where laws reading ``xd / x`` are singular): the
  lattice gains the ``x0`` lines at 0 and at 1, 2, 4, ... grid steps from it (fewer than
  ``coarse``), so that boxes beside the singular line are as narrow as their distance to it.
"""

import dataclasses
import itertools
import math

import numpy as np

#: Outcome code of a state not integrated yet (as the result files' fill value).
UNKNOWN = -1
#: The values of ``[refine] boundaries``.
BOUNDARIES = ("outcome", "balance")


@dataclasses.dataclass(frozen=True)
class RefineSettings:
    """The ``[refine]`` section of a sweep config.

    Attributes:
        coarse: lattice spacing of level 0 [grid steps], >= 1 (``min(coarse, n - 1)`` on
            an axis with ``n`` points); one for every axis, or a tuple of four, one per
            axis ``(x0, z0, xd0, zd0)``, so that a short axis of a 4D grid is not forced to
            a lattice of two points.
        audit: states of the inferred ones integrated as a check in each audit round: a
            share in ``[0, 1)``, or a count when >= 1.
        audit_rounds: the most audit rounds, >= 0.
        closed_form_check: integrate every inferred state that disagrees with the law's
            closed-form region (where it has one).
        follow_errors: integrate the boxes beside every wrongly inferred state found.
        mirror_check: integrate the boxes of mirror pairs off (where the grid, the foot and
            the law are mirror-symmetric).
        zero_lines: add lattice lines near ``x0 = 0`` (on a point foot).
        boundaries: ``"outcome"`` (every outcome boundary is refined: a box is uniform when
            its corners have one outcome) or ``"balance"`` (only the balanced / not
            balanced boundary: a box is uniform when its corners all balance or all fail;
            the audit, the checks and the faces compare balance only). In ``"balance"``
            mode an inferred failing state takes the failure most frequent among the
            corners of its box (the smallest code on a tie), and on a face of boxes of
            several failures the smallest code; the ``simulated`` field says which states'
            kinds were resolved by integration.
    """

    coarse: int | tuple[int, int, int, int] = 16
    audit: float = 0.002
    audit_rounds: int = 3
    closed_form_check: bool = True
    follow_errors: bool = True
    mirror_check: bool = True
    zero_lines: bool = True
    boundaries: str = "outcome"

    def coarse_along(self, axis: int) -> int:
        """The level-0 spacing along axis ``axis`` (0 .. 3: x0, z0, xd0, zd0) [grid steps]."""
        return self.coarse[axis] if isinstance(self.coarse, tuple) else self.coarse

    def as_fingerprint(self) -> dict:
        """The settings as the fingerprint holds them: ``boundaries`` only where it is not
        ``"outcome"``, so that a config without the key keeps the fingerprint it had."""
        entries = dataclasses.asdict(self)
        if self.boundaries == "outcome":
            del entries["boundaries"]
        return entries

    def sample_size(self, inferred: int) -> int:
        """States an audit round draws of ``inferred`` inferred ones."""
        wanted = int(self.audit) if self.audit >= 1 else math.ceil(self.audit * inferred)
        return min(wanted, inferred)


def lattice_axis(n: int, coarse: int) -> np.ndarray:
    """Level-0 indices along an axis of ``n`` points: every ``min(coarse, n - 1)``-th and the
    last."""
    if n == 1:
        return np.zeros(1, np.int64)
    step = min(coarse, n - 1)
    return np.unique(np.append(np.arange(0, n, step), n - 1))


def zero_lines(x0, coarse: int) -> np.ndarray:
    """Extra lattice indices of an ``x0`` axis [m] crossing or touching 0: the point
    nearest 0 and those 1, 2, 4, ... (< ``coarse``) grid steps from it on each side; empty
    where the axis stays on one side of 0."""
    x0 = np.asarray(x0, float)
    if x0.size < 2 or x0.min() > 0 or x0.max() < 0:
        return np.empty(0, np.int64)
    nearest = int(np.argmin(np.abs(x0)))
    steps = [0] + [2**j for j in range(max(1, int(coarse).bit_length())) if 2**j < coarse]
    lines = np.array([nearest + sign * step for step in steps for sign in (-1, 1)], np.int64)
    return np.unique(lines[(lines >= 0) & (lines < x0.size)])


@dataclasses.dataclass(frozen=True)
class RefineChecks:
    """What the sweep gives the refinement of one controller for its checks.

    Attributes:
        closed_form: per state, whether the closed-form region the law is compared with
            holds it (bool, the grid's shape), or None (no region, or the check is off).
        balanced: the outcome code of balance, to read the closed form's verdict against.
        mirror: whether mirrored states must end alike (grid, foot and law symmetric, the
            check on): state ``(i, j, k, l)`` mirrors to ``(n - 1 - i, j, m - 1 - k, l)``.
        lattice_lines: extra lattice indices per axis (``zero_lines`` on ``x0``), or None.
        outside_only: check only the inferred balanced states outside the region (under
            limits, which the closed forms ignore, the region is an outer bound).
    """

    closed_form: np.ndarray | None = None
    balanced: int = 0
    mirror: bool = False
    lattice_lines: tuple | None = None
    outside_only: bool = False


class Refinement:
    """The rounds of the refinement of one controller's outcomes.

    Use: ``indices = r.first_round()``; then, while ``indices.size``, integrate them and
    ``indices = r.next_round(outcomes)``. :attr:`phase` names the round asked for last
    (``"lattice"``, ``"refine"``, ``"faces"``, ``"closed form"``, ``"closed form refine"``,
    ``"errors"``, ``"mirror"``, ``"audit"``, ``"audit refine"``, ``"done"``). The rounds
    depend only on the shape, the settings, the checks, the seed and the outcomes, so a
    resumed sweep that replays the outcomes gets the same rounds.

    Args:
        shape: the grid's shape.
        settings: the :class:`RefineSettings`.
        seed: the audit's random seed (from the sweep's fingerprint).
        checks: the :class:`RefineChecks` (none by default).
    """

    def __init__(self, shape, settings: RefineSettings, seed: int, checks=None):
        self.shape = tuple(int(n) for n in shape)
        self.settings = settings
        self.seed = int(seed)
        self.checks = checks if checks is not None else RefineChecks()
        self._by_balance = settings.boundaries == "balance"
        #: States each check integrated, by phase (``"closed form"``, ``"errors"``,
        #: ``"mirror"``).
        self.checked = {"closed form": 0, "errors": 0, "mirror": 0}
        self._box_of = None  # per state, the index of a smallest uniform box holding it
        #: Outcome of every integrated state, ``UNKNOWN`` elsewhere.
        self.outcome = np.full(self.shape, UNKNOWN, np.int8)
        self.phase = "lattice"
        #: Per audit round: ``{"sample": n, "mismatches": {(inferred, integrated): count}}``.
        self.audits: list[dict] = []
        self._asked = np.empty(0, np.int64)
        self._pending = np.empty((0, 2, len(self.shape)), np.int64)  # boxes (lo, hi)
        self._uniform_boxes = []  # arrays (B, 2, d) of uniform boxes
        self._uniform_outcomes = []  # arrays (B,) of their outcomes
        self._first = self._conflict = None  # the painted boxes, once the splitting ends
        self._inferred = None  # ``_first`` less what is integrated or disputed
        self._integrated = []  # the states integrated, one array per round (disjoint)
        self._closed_form_checked = False
        self._mirror_off_inferred = None  # mirror pairs off with both sides inferred
        self._inferred_before = np.empty(0, np.int8)  # of the audit sample

    @property
    def audit_clean(self) -> bool:
        """Whether the last audit round found no mismatch."""
        return bool(self.audits) and not self.audits[-1]["mismatches"]

    # ----------------------------------------------------------------------------------
    # Rounds

    def first_round(self) -> np.ndarray:
        """Flat indices of the lattice (level 0), sorted."""
        axes = [
            lattice_axis(n, self.settings.coarse_along(axis)) for axis, n in enumerate(self.shape)
        ]
        for axis, extra in enumerate(self.checks.lattice_lines or ()):
            if extra is not None and len(extra) and self.shape[axis] > 1:
                axes[axis] = np.union1d(axes[axis], np.asarray(extra, np.int64))
        lows = [a[:-1] if a.size > 1 else a for a in axes]
        highs = [a[1:] if a.size > 1 else a for a in axes]
        self._pending = np.stack([_product(lows), _product(highs)], axis=1)
        self.phase = "lattice"
        return self._ask(np.ravel_multi_index(_product(axes).T, self.shape))

    def next_round(self, outcomes) -> np.ndarray:
        """Record the outcomes of the states asked for last (in their order); the sorted
        flat indices of the next round, empty once the refinement is done."""
        outcomes = np.asarray(outcomes, np.int8)
        if outcomes.shape != self._asked.shape:
            raise ValueError(f"{outcomes.size} outcomes for {self._asked.size} states")
        if self.phase == "audit":
            self._record_audit(outcomes)
        self.outcome.flat[self._asked] = outcomes
        self._integrated.append(self._asked)
        if self._inferred is not None:  # integrated now: no longer inferred
            self._inferred.flat[self._asked] = UNKNOWN
        if self.phase in ("lattice", "refine"):
            wanted = self._split_until_unknown()
            if wanted.size:
                self.phase = "refine"
                return self._ask(wanted)
            conflicts = self._fill()
            if conflicts.size:
                self.phase = "faces"
                return self._ask(conflicts)
        if self.phase == "closed form":
            wrong = self._asked[self._key(outcomes) != self._key(self._inferred_before)]
            self.phase = "closed form refine"
            wanted = self._unknown_in(self._smallest_boxes(wrong))
            if wanted.size:
                return self._ask(wanted)
        if self.phase == "audit" and self.audits[-1]["mismatches"]:
            missed = self._key(outcomes) != self._key(self._inferred_before)
            boxes = self._smallest_boxes(self._asked[missed])
            self.phase = "audit refine"
            wanted = self._unknown_in(boxes)
            if wanted.size:
                return self._ask(wanted)
        wanted, phase = self._checks_wanted()
        if wanted.size:
            self.phase = phase
            self.checked[phase] += int(wanted.size)
            return self._ask(wanted)
        if self.phase == "audit" or len(self.audits) >= self.settings.audit_rounds:
            return self._done()
        return self._audit()

    def inferred(self) -> np.ndarray:
        """Per state, the outcome of the uniform boxes holding it where it was not
        integrated and they agree; ``UNKNOWN`` elsewhere (integrated, disputed, or no box
        painted yet)."""
        if self._first is None:
            return np.full(self.shape, UNKNOWN, np.int8)
        if self._inferred is None:
            integrated = self.outcome != UNKNOWN
            self._inferred = np.where(integrated | self._conflict, UNKNOWN, self._first)
        return self._inferred

    def final_outcome(self) -> np.ndarray:
        """Integrated outcomes where integrated, inferred ones elsewhere."""
        return np.where(self.outcome != UNKNOWN, self.outcome, self.inferred())

    # ----------------------------------------------------------------------------------
    # Splitting

    def _key(self, outcomes) -> np.ndarray:
        """What the refinement compares of outcomes: the outcome itself, or in ``"balance"``
        mode whether it is balance (``UNKNOWN`` stays ``UNKNOWN``)."""
        outcomes = np.asarray(outcomes)
        if not self._by_balance:
            return outcomes
        key = (outcomes == self.checks.balanced).astype(np.int8)
        return np.where(outcomes == UNKNOWN, np.int8(UNKNOWN), key)

    def _painted(self, corners: np.ndarray) -> np.ndarray:
        """The outcome of each uniform box from its corners ``(B, 2^d)``: the first
        corner's; in ``"balance"`` mode the most frequent outcome (the smallest on a tie)."""
        if not self._by_balance or not corners.size:
            return corners[:, 0] if corners.size else np.empty(0, np.int8)
        codes = np.unique(corners)
        counts = np.stack([np.sum(corners == code, axis=1) for code in codes], 1)
        return codes[np.argmax(counts, axis=1)].astype(np.int8)

    def _ask(self, indices) -> np.ndarray:
        self._asked = np.unique(np.asarray(indices, np.int64))
        return self._asked

    def _done(self) -> np.ndarray:
        self.phase = "done"
        return self._ask(np.empty(0, np.int64))

    def _corners(self, boxes: np.ndarray) -> np.ndarray:
        """Flat indices of the ``2^d`` corners of each box, ``(B, 2^d)``: the lower
        corner's plus, per axis taken at its upper end, the box's extent times the axis's
        stride (in the order of ``itertools.product((False, True), repeat=d)``)."""
        strides = np.cumprod((*self.shape[1:], 1)[::-1])[::-1]
        low = boxes[:, 0] @ strides
        steps = (boxes[:, 1] - boxes[:, 0]) * strides  # (B, d)
        patterns = np.array(list(itertools.product((0, 1), repeat=len(self.shape))))
        return low[:, None] + steps @ patterns.T

    def _split_until_unknown(self) -> np.ndarray:
        """Sort the pending boxes (corners all integrated) into uniform ones, kept, and
        mixed ones, split; until the new boxes have corners not integrated yet, which are
        returned (empty: no box left to split)."""
        while self._pending.shape[0]:
            boxes = self._pending
            corners = self.outcome.flat[self._corners(boxes)]
            keys = self._key(corners)
            uniform = np.all(keys == keys[:, :1], axis=1)
            self._uniform_boxes.append(boxes[uniform])
            self._uniform_outcomes.append(self._painted(corners[uniform]))
            mixed = boxes[~uniform]
            self._pending = _halves(mixed[np.any(mixed[:, 1] - mixed[:, 0] > 1, axis=1)])
            if self._pending.shape[0]:
                wanted = np.unique(self._corners(self._pending))
                wanted = wanted[self.outcome.flat[wanted] == UNKNOWN]
                if wanted.size:
                    return wanted
        return np.empty(0, np.int64)

    def _fill(self) -> np.ndarray:
        """Paint the uniform boxes once the splitting is over: per state, the outcome the
        boxes holding it give, and whether two of them disagree. Returns the states so
        disputed that were not integrated (to integrate); from then on :meth:`inferred`
        only masks what gets integrated.

        Each outcome's boxes are counted per state with an n-dimensional difference
        array (a +-1 at the corners, then a cumulative sum per axis), so the cost does
        not grow with the number of boxes."""
        boxes = self._boxes()
        outcomes = np.concatenate([*self._uniform_outcomes, np.empty(0, np.int8)])
        first = np.full(self.shape, UNKNOWN, np.int8)
        claims = {}  # per key, the states boxes of it hold
        values = np.unique(outcomes)
        coverage = _covered_by_value(self.shape, boxes, outcomes, values)
        # In "balance" mode the smallest failure code wins a face: painted last.
        for value in values[::-1] if self._by_balance else values:
            covered = coverage[value]
            first[covered] = value
            key = int(self._key(value))
            claims[key] = claims[key] | covered if key in claims else covered
        count = sum(c.astype(np.int8) for c in claims.values()) if claims else 0
        self._first, self._conflict = first, np.asarray(count) > 1
        self._inferred = None
        return np.flatnonzero(self._conflict & (self.outcome == UNKNOWN))

    def _boxes(self) -> np.ndarray:
        """Every uniform box so far, ``(B, 2, d)``."""
        return np.concatenate([*self._uniform_boxes, np.empty((0, 2, len(self.shape)), int)])

    def _smallest_boxes(self, indices: np.ndarray) -> np.ndarray:
        """Every smallest uniform box holding each of the states ``indices``."""
        boxes = self._boxes()
        volume = np.prod(boxes[:, 1] - boxes[:, 0] + 1, axis=1)
        chosen = []
        for point in np.stack(np.unravel_index(indices, self.shape), axis=1):
            holds = np.all((boxes[:, 0] <= point) & (point <= boxes[:, 1]), axis=1)
            if holds.any():
                chosen.append(boxes[holds & (volume == volume[holds].min())])
        return np.concatenate([*chosen, np.empty((0, 2, len(self.shape)), int)])

    def _unknown_in(self, boxes: np.ndarray) -> np.ndarray:
        wanted = []
        for lo, hi in boxes:
            box = tuple(slice(a, b + 1) for a, b in zip(lo, hi))
            local = np.argwhere(self.outcome[box] == UNKNOWN) + lo
            wanted.append(np.ravel_multi_index(local.T, self.shape))
        return np.unique(np.concatenate([*wanted, np.empty(0, np.int64)]))

    # ----------------------------------------------------------------------------------
    # Checks

    def _checks_wanted(self) -> tuple[np.ndarray, str]:
        """The states the next check round integrates, and its phase; empty when both
        checks pass. The closed-form check comes first; it finds nothing after its first
        round (inferred outcomes never change, only their number falls)."""
        inferred = self.inferred()
        # Inferred outcomes never change and their states only fall in number, so once the
        # states of the first check are integrated, no inferred state disagrees any more.
        if (
            self.checks.closed_form is not None
            and self.settings.closed_form_check
            and not self._closed_form_checked
        ):
            self._closed_form_checked = True
            admitted = np.asarray(self.checks.closed_form, bool)
            known = inferred != UNKNOWN
            balanced = inferred == self.checks.balanced
            disagree = balanced & ~admitted if self.checks.outside_only else balanced != admitted
            disagree &= known
            wanted = np.flatnonzero(disagree)
            if wanted.size:
                self._inferred_before = inferred.flat[wanted]
                return wanted, "closed form"
        if self.settings.follow_errors:
            wanted = self._errors_wanted(inferred)
            if wanted.size:
                return wanted, "errors"
        if self.checks.mirror and self.settings.mirror_check:
            return self._mirror_wanted(inferred), "mirror"
        return np.empty(0, np.int64), "mirror"

    def _errors_wanted(self, inferred: np.ndarray) -> np.ndarray:
        """Every state not integrated in the smallest uniform box of each inferred state
        beside a state found wrongly inferred."""
        integrated = self._integrated_states()
        first = self._first.flat[integrated]
        # A disputed state (on a face of boxes of two outcomes) is wrong for one of them.
        differs = self._key(self.outcome.flat[integrated]) != self._key(first)
        wrong = integrated[(first != UNKNOWN) & differs | self._conflict.flat[integrated]]
        if not wrong.size:
            return np.empty(0, np.int64)
        beside = _neighbourhood(wrong, self.shape)
        return self._unknown_in_boxes_of(beside[inferred.flat[beside] != UNKNOWN])

    def _mirror_wanted(self, inferred: np.ndarray) -> np.ndarray:
        """Every state not integrated in the smallest uniform box holding the inferred
        side of each mirror pair whose outcomes differ.

        A pair with both sides inferred is off where the painting says so: those pairs are
        found once (a pass over the grid), then only those still inferred kept. A pair
        with an integrated side is found from the integrated states."""
        if self._mirror_off_inferred is None:
            key = self._key(inferred)
            twin = key[::-1, :, ::-1, :]
            off = (key != twin) & (key != UNKNOWN) & (twin != UNKNOWN)
            self._mirror_off_inferred = np.flatnonzero(off)
        both = self._mirror_off_inferred
        both = both[(inferred.flat[both] != UNKNOWN) & (inferred.flat[self._twin(both)] != UNKNOWN)]
        self._mirror_off_inferred = both
        integrated = self._integrated_states()
        twin = self._twin(integrated)
        painted = inferred.flat[twin]
        outcome = self._key(self.outcome.flat[integrated])
        one = twin[(painted != UNKNOWN) & (self._key(painted) != outcome)]
        return self._unknown_in_boxes_of(np.union1d(both, one))

    def _twin(self, indices: np.ndarray) -> np.ndarray:
        """The flat index of the mirror state of each of ``indices``: ``(i, j, k, l)`` to
        ``(n - 1 - i, j, m - 1 - k, l)``."""
        i, j, k, m = np.unravel_index(indices, self.shape)
        n, _, p, _ = self.shape
        return np.ravel_multi_index((n - 1 - i, j, p - 1 - k, m), self.shape)

    def _integrated_states(self) -> np.ndarray:
        """Flat indices of every integrated state (in the order of the rounds)."""
        if len(self._integrated) > 1:
            self._integrated = [np.concatenate(self._integrated)]
        return self._integrated[0] if self._integrated else np.empty(0, np.int64)

    def _unknown_in_boxes_of(self, indices: np.ndarray) -> np.ndarray:
        """The states not integrated in a smallest uniform box of each of the inferred
        states ``indices`` (one box each)."""
        if not indices.size:
            return indices
        boxes = self._boxes()[np.unique(self._box_of_states(indices))]
        return self._unknown_in(boxes)

    def _box_of_states(self, indices: np.ndarray) -> np.ndarray:
        """Per state of ``indices``, the index (in :meth:`_boxes`) of a smallest uniform box
        holding it, of equal volumes the highest (-1: none), as
        :meth:`_paint_smallest_boxes` has it. For few states the boxes are searched (on
        fig6_fine the errors check asks for 76 states, and painting the 16 M took 0.4 s
        per controller); for many the grid is painted once."""
        boxes = self._boxes()
        # Along the longest axis a box reaches at most ``reach`` states: only the boxes
        # whose lower corner lies that close below a state can hold it.
        axis = int(np.argmax(self.shape))
        reach = int((boxes[:, 1, axis] - boxes[:, 0, axis]).max(initial=0))
        candidates = len(boxes) * (reach + 1) / self.shape[axis]
        search_ns = indices.size * (_SEARCH_NS + _SEARCH_NS_PER_BOX * candidates)
        if search_ns > _PAINT_NS_PER_STATE * math.prod(self.shape):
            if self._box_of is None:
                self._box_of = self._paint_smallest_boxes()
            return self._box_of.flat[indices].astype(np.int64)
        order = np.argsort(boxes[:, 0, axis], kind="stable")
        lows = boxes[order, 0, axis]
        volume = np.prod(boxes[:, 1] - boxes[:, 0] + 1, axis=1)
        found = np.full(indices.size, -1, np.int64)
        for i, point in enumerate(np.stack(np.unravel_index(indices, self.shape), axis=1)):
            first = np.searchsorted(lows, point[axis] - reach, "left")
            last = np.searchsorted(lows, point[axis], "right")
            near = order[first:last]
            holding = near[np.all((boxes[near, 0] <= point) & (point <= boxes[near, 1]), 1)]
            if holding.size:
                smallest = volume[holding] == volume[holding].min()
                found[i] = holding[smallest].max()
        return found

    def _paint_smallest_boxes(self) -> np.ndarray:
        """Per state, the index (in :meth:`_boxes`) of a smallest uniform box holding it,
        -1 where none does: the boxes painted from the largest to the smallest. They do not
        change once the splitting is over, so this is done once."""
        boxes = self._boxes()
        extent = boxes[:, 1] - boxes[:, 0] + 1
        volume = np.prod(extent, axis=1)
        # Painted one by one from the largest to the smallest (stable), a state keeps the
        # last box of the smallest volume holding it: of equal volumes, the highest index.
        # That is the box of highest priority (smaller volume first, then higher index), a
        # maximum over the boxes holding the state, which any order of painting computes.
        volumes = np.unique(volume)
        rank = len(volumes) - 1 - np.searchsorted(volumes, volume)  # the smallest: highest
        bits = max(int(len(boxes)).bit_length(), 1)  # the index in the low bits
        priority = (rank.astype(np.int64) << bits) | np.arange(len(boxes))
        highest = np.full(self.shape, -1, np.int64)
        shape_key = np.ravel_multi_index(extent.T, tuple(extent.max(axis=0) + 1))
        for key in np.unique(shape_key):
            members = np.flatnonzero(shape_key == key)
            _paint_highest(highest, boxes[members, 0], extent[members[0]], priority[members])
        box_of = (highest & ((1 << bits) - 1)).astype(np.int32)
        box_of[highest < 0] = -1
        return box_of

    # ----------------------------------------------------------------------------------
    # Audit

    def _audit(self) -> np.ndarray:
        """A sample of the inferred states, drawn with this round's seed."""
        candidates = np.flatnonzero(self.inferred() != UNKNOWN)
        size = self.settings.sample_size(candidates.size)
        if size == 0:
            return self._done()
        rng = np.random.default_rng([self.seed, len(self.audits)])
        sample = rng.choice(candidates, size=size, replace=False)
        self.audits.append({"sample": int(size), "mismatches": {}})
        self._inferred_before = self.inferred().flat[np.sort(sample)]
        self.phase = "audit"
        return self._ask(sample)

    def _record_audit(self, outcomes: np.ndarray) -> None:
        """Count the sample's mismatches by ``(inferred, integrated)`` pair, in the order
        of their first occurrence in the sample."""
        mismatches = self.audits[-1]["mismatches"]
        guessed = np.asarray(self._inferred_before)
        off = self._key(guessed) != self._key(outcomes)
        pairs = np.stack([guessed[off], outcomes[off]], axis=1).astype(np.int64)
        if not len(pairs):
            return
        unique, first, counts = np.unique(pairs, axis=0, return_index=True, return_counts=True)
        for index in np.argsort(first):
            key = (int(unique[index, 0]), int(unique[index, 1]))
            mismatches[key] = mismatches.get(key, 0) + int(counts[index])


#: What finding the smallest box of states costs here [ns] (``_box_of_states``): per state
#: searched, per box looked at, and per grid state painted instead.
_SEARCH_NS, _SEARCH_NS_PER_BOX, _PAINT_NS_PER_STATE = 20_000, 50, 25


#: Box counts packed per int32 word by :func:`_covered_by_value`: a state is in at most
#: ``2^d <= 16`` boxes of one value, so 5 bits hold a count, and 6 counts fit below the sign.
_COUNT_BITS, _COUNTS_PER_WORD = 5, 6


def _covered_by_value(shape, boxes: np.ndarray, outcomes: np.ndarray, values) -> dict:
    """Per value of ``values``, the mask of the states that at least one of the closed
    ``boxes`` of that outcome holds: counted per state with an n-dimensional difference array (a +-1
    at the corners, then a cumulative sum per axis), the arrays of up to
    ``_COUNTS_PER_WORD`` values packed into one int32 array so that one set of cumulative
    sums serves them all (exact: each packed count ends between 0 and 16, whatever the
    partial sums' signs on the way)."""
    wide = [n > 1 for n in shape]
    wide_axes = np.flatnonzero(wide)
    padded = tuple(n + 1 if w else n for n, w in zip(shape, wide))
    coverage = {}
    values = list(values)
    for start in range(0, len(values), _COUNTS_PER_WORD):
        group = values[start : start + _COUNTS_PER_WORD]
        counts = np.zeros(padded, np.int32)
        for k, value in enumerate(group):
            chosen = boxes[outcomes == value]
            lo, hi = chosen[:, 0], chosen[:, 1] + np.array(wide, np.int64)
            for upper in itertools.product((False, True), repeat=sum(wide)):
                choice = np.zeros(len(shape), bool)
                choice[wide_axes] = upper
                corner = np.where(choice, hi, lo)
                sign = -1 if sum(upper) % 2 else 1
                np.add.at(counts, tuple(corner.T), np.int32(sign << (_COUNT_BITS * k)))
        for axis in wide_axes:
            _cumulative_sum(counts, axis, last=axis == wide_axes[-1])
        inside = counts[tuple(slice(0, n) for n in shape)]
        for k, value in enumerate(group):
            field = np.int32(((1 << _COUNT_BITS) - 1) << (_COUNT_BITS * k))
            coverage[value] = (inside & field) != 0
    return coverage


def _paint_highest(highest: np.ndarray, lows: np.ndarray, shape, values: np.ndarray) -> None:
    """Raise ``highest`` to ``values[b]`` on every state of box ``b`` (corner ``lows[b]``,
    extent ``shape``), whichever is larger. Many boxes: one step per offset inside a box
    (a box's states are distinct, so no index repeats within a step); few: one per box."""
    offsets = _product([np.arange(n) for n in shape])
    if len(values) < len(offsets):
        for low, value in zip(lows, values):
            view = highest[tuple(slice(a, a + n) for a, n in zip(low, shape))]
            np.maximum(view, value, out=view)
        return
    flat = highest.reshape(-1)
    corners = np.ravel_multi_index(lows.T, highest.shape)
    order = np.argsort(corners)  # in memory order: each step walks the array forwards
    corners, values = corners[order], values[order]
    for step in np.ravel_multi_index(offsets.T, highest.shape):
        states = corners + step
        flat[states] = np.maximum(flat[states], values)


def _cumulative_sum(counts: np.ndarray, axis: int, last: bool) -> None:
    """``counts`` summed cumulatively along ``axis`` in place. Along an axis before the
    last wide one, slice by slice: each slice is a contiguous block, and the loop is ~15x
    faster there than ``np.cumsum`` (a 4001^2 plane: 0.013 s against 0.19 s); along the
    last wide axis ``np.cumsum`` is."""
    if last:
        np.cumsum(counts, axis=axis, dtype=counts.dtype, out=counts)
        return
    view = np.moveaxis(counts, axis, 0)
    for i in range(1, view.shape[0]):
        view[i] += view[i - 1]


def _neighbourhood(indices: np.ndarray, shape) -> np.ndarray:
    """The flat indices of every state within one step of one of ``indices`` along every
    axis, diagonals included (the ``3^d`` neighbourhood, clipped to the grid), sorted."""
    steps = [(-1, 0, 1) if n > 1 else (0,) for n in shape]
    offsets = np.array(list(itertools.product(*steps)))
    found = [np.empty(0, np.int64)]
    # In blocks, so that the neighbours of many states (81 each in 4D) stay tens of MB.
    for start in range(0, indices.size, _NEIGHBOURHOOD_BLOCK):
        points = np.stack(np.unravel_index(indices[start : start + _NEIGHBOURHOOD_BLOCK], shape), 1)
        near = (points[:, None, :] + offsets[None]).reshape(-1, len(shape))
        near = near[np.all((near >= 0) & (near < np.asarray(shape)), axis=1)]
        found.append(np.unique(np.ravel_multi_index(near.T, shape)))
    return np.unique(np.concatenate(found))


#: States whose neighbours :func:`_neighbourhood` lists at a time.
_NEIGHBOURHOOD_BLOCK = 16_384


def _product(axes) -> np.ndarray:
    """Every combination of the index arrays ``axes``, ``(N, d)``."""
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))


def _halves(boxes: np.ndarray) -> np.ndarray:
    """Each box split at its midpoints (rounded down) along every axis wider than one
    step: up to ``2^d`` boxes each."""
    if not boxes.shape[0]:
        return np.empty((0, 2, boxes.shape[2]), np.int64)
    lo, hi = boxes[:, 0], boxes[:, 1]
    mid = (lo + hi) // 2
    wide = (hi - lo) > 1
    parts = []
    for upper in itertools.product((False, True), repeat=boxes.shape[2]):
        upper = np.array(upper)
        keep = np.all(wide | ~upper, axis=1)  # no upper half along an axis not split
        new_lo = np.where(upper & wide, mid, lo)
        new_hi = np.where(~upper & wide, mid, hi)
        parts.append(np.stack([new_lo[keep], new_hi[keep]], axis=1))
    return np.concatenate(parts)
