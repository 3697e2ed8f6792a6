"""Why a simulated map and its closed-form region disagree, state by state.

A state disagrees where the map balances it and the closed form does not, or the other way
round. Its reason comes from its own integrated trajectory (``outcome``, ``max_z``,
``t_end`` and the file's ``t_max``, ``z_final`` and ``[limits]``), never from the closed
form: the closed form only says which states disagree, and which of the two admits them.
The reasons, in their order of precedence (the first that holds is the state's reason):

``limits``
    With ``[limits]`` active, the closed form admits the state and it ended in a limit
    outcome (FORCE_LIMIT, LEG_LENGTH_LIMIT, SLIPPED): the closed forms ignore limits. First,
    because a limit decides a trajectory at the first instant it is broken, before whatever
    the path would have done next (a climb breaks a leg-length bound on its way up).
``singular``
    SINGULAR after its path climbed above :data:`CLIMB_FACTOR` ``z_final``: the law's
    singularity (by its margin, or x = 0 reached unconverged) met at a height where the
    integration's relative tolerance is metres of error. Before ``horizon``, since it says
    how such a climb ended.
``horizon``
    The closed form admits the state, the map does not, and it either ran out of time
    (TIMEOUT with ``t_end`` at ``t_max``) or its path climbed above :data:`CLIMB_FACTOR`
    ``z_final`` whatever its outcome. Near ``x0 = 0`` the laws that divide by ``x`` throw the
    CoM kilometres up (``vhip-roa simulate --x0 -0.0005 --xd0 1.0`` reaches 2.8e5 m and times
    out at 200 s): (25) admits such a state, but no simulation of finite horizon and
    tolerance can follow it down again.
``sampled``
    The law was sampled (``[controllers] rate``), the closed form admits the state and the
    sampled law did not balance it: the closed forms are those of the continuous law, and a
    held input loses states the continuous one keeps (``docs/digital.md``). A state the
    sampled law balances outside the closed form stays unexplained.
``unexplained``
    Everything else, whatever the outcome: a state balanced by the map outside the closed
    form, or one the closed form admits that failed low and early, is a real mismatch. So is
    an inferred (not integrated) disagreeing state of a boundary-adaptive sweep: it has no
    trajectory to give a reason. A refined sweep integrates every state that disagrees with
    its closed form, so files it writes now have none.

Everything is computed on the disagreeing states only (a 4001^2 Fig 6 file has ~18,000),
reading only the fields named above at them
(:meth:`vhip_jax.sweep.result_reader.LazyArrays.read_at`).
"""

import dataclasses

import numpy as np

from vhip_jax.closed_forms import REGION
from vhip_jax.core.errors import ResultFileError
from vhip_jax.core.outcomes import LIMIT_OUTCOMES, Outcome

LIMITS, SINGULAR, HORIZON, SAMPLED = "limits", "singular", "horizon", "sampled"
UNEXPLAINED = "unexplained"
#: The reasons that explain a disagreement, in their order of precedence.
REASONS = (LIMITS, SINGULAR, HORIZON, SAMPLED)
#: Every label a disagreeing state can get; a state's code is its place here.
LABELS = (*REASONS, UNEXPLAINED)
#: The code of a state that does not disagree (in :meth:`DisagreementReasons.grid`).
AGREES = -1
#: The labels in words, for legends, ``info``, ``compare --markdown`` and the report.
REASON_WORDS = {
    LIMITS: "removed by the limits",
    SINGULAR: "singular after a climb",
    HORIZON: "beyond the horizon",
    SAMPLED: "lost to sampling",
    UNEXPLAINED: "unexplained",
}

#: What each label means, in one line (the Markdown of ``compare`` and the report).
REASON_MEANINGS = {
    LIMITS: "the closed form admits it, a [limits] bound removed it (the closed forms "
    "ignore limits)",
    SINGULAR: "SINGULAR after its path climbed above 10 z_final",
    HORIZON: "the closed form admits it and it timed out at t_max, or its path climbed "
    "above 10 z_final",
    SAMPLED: "the closed form admits it and the law, sampled at the control rate, did not "
    "balance it (the closed forms are the continuous law's)",
    UNEXPLAINED: "anything else, whatever the outcome",
}
#: What :data:`REASON_MEANINGS` adds for a boundary-adaptive sweep's unexplained states.
INFERRED_MEANING = "; an inferred (not integrated) disagreeing state has no trajectory: unexplained"

#: Height [multiples of z_final, -] above which a path has climbed past what a simulation
#: can follow back: at 10 z_final a relative tolerance of 1e-6 is already 1e-5 z_final of
#: error, the balance tolerance, and the paths near x0 = 0 that (25) admits climb to 1e3 ..
#: 1e5 z_final.
CLIMB_FACTOR = 10.0
#: Relative tolerance [-] on ``t_end >= t_max`` for a TIMEOUT to count as reached at the
#: horizon (``t_end`` is stored in float64, as ``t_max``).
HORIZON_TIME_TOLERANCE = 1e-9
#: The fields a reason is read from (besides ``outcome``).
FIELDS = ("max_z", "t_end")


@dataclasses.dataclass(frozen=True)
class DisagreementReasons:
    """The reason of each disagreeing state of one controller.

    Attributes:
        shape: the grid's shape.
        flat: C-order flat indices of the disagreeing states, increasing.
        codes: per disagreeing state, its label's place in :data:`LABELS` (int8).
        integrated: per disagreeing state, whether it was integrated (not inferred).
    """

    shape: tuple
    flat: np.ndarray
    codes: np.ndarray
    integrated: np.ndarray

    def counts(self) -> dict:
        """Disagreeing states by reason: every key of :data:`REASONS`, 0 where none
        (``compare --json``'s ``disagreements_explained``)."""
        found = np.bincount(self.codes, minlength=len(LABELS))
        return {reason: int(found[LABELS.index(reason)]) for reason in REASONS}

    @property
    def unexplained(self) -> int:
        """Disagreeing states with no reason (``disagreements_unexplained``)."""
        return int(np.count_nonzero(self.codes == LABELS.index(UNEXPLAINED)))

    @property
    def explained(self) -> int:
        return int(self.codes.size) - self.unexplained

    def grid(self) -> np.ndarray:
        """The codes on the grid (int8, ``shape``): :data:`AGREES` where a state does not
        disagree (or is not computed), else its label's place in :data:`LABELS`."""
        codes = np.full(int(np.prod(self.shape)), AGREES, np.int8)
        codes[self.flat] = self.codes
        return codes.reshape(self.shape)


def disagreement_reasons(result, name: str, closed_form=None) -> DisagreementReasons:
    """The reason of each state where controller ``name`` of ``result`` (a
    :class:`vhip_jax.SweepResult`) and its closed-form region disagree.

    Args:
        closed_form: the region's values on the grid (1 where it admits a state); default
            the ones stored for the region the controller is paired with.
    """
    data = result.controller(name)
    if closed_form is None:
        pairing = result.paired_closed_form(name)
        if pairing is None or pairing[0].kind != REGION:
            raise ResultFileError(
                f"{str(result.path)!r}: controller {name!r} has no closed-form region to "
                "disagree with; pass the region's values as closed_form"
            )
        closed_form = pairing[1]
    admitted = np.asarray(closed_form).astype(bool)
    disagree = data.computed & (data["balanced"].astype(bool) != admitted)
    flat = np.flatnonzero(disagree)
    return reasons_at(result, name, flat, admitted.reshape(-1)[flat])


def reasons_at(result, name: str, flat, admitted) -> DisagreementReasons:
    """The reasons of the disagreeing states ``flat`` (C-order flat indices, increasing) of
    controller ``name``; ``admitted``: whether the closed form admits each of them."""
    data = result.controller(name)
    flat = np.asarray(flat, np.int64)
    read = getattr(data.fields, "read_at", None)

    def at(field):
        if read is not None:
            return read(field, flat)
        return np.asarray(data.fields[field]).reshape(-1)[flat]

    integrated = _integrated(data, flat)
    codes = classify(
        canonical_outcomes(at("outcome"), data.outcome_names),
        np.asarray(admitted, bool),
        max_z=at("max_z") if "max_z" in data.fields else np.full(flat.size, np.nan),
        t_end=at("t_end") if "t_end" in data.fields else np.full(flat.size, np.nan),
        integrated=integrated,
        z_final=result.z_final,
        t_max=_t_max(result),
        limits_active=bool(result.limits.any),
        sampled=_sampled(result),
    )
    return DisagreementReasons(tuple(result.grid.shape), flat, codes, integrated)


def canonical_outcomes(stored, outcome_names: dict) -> np.ndarray:
    """Stored outcome codes as this version's :class:`vhip_jax.core.outcomes.Outcome`
    codes, by the file's own names (``ControllerResult.outcome_names``); -1 for a name this
    version does not know."""
    stored = np.asarray(stored)
    known = {o.name: int(o) for o in Outcome}
    names = outcome_names or {int(o): o.name for o in Outcome}
    table = np.full(256, -1, np.int16)  # by stored code + 128 (int8 codes)
    for code, name in names.items():
        if -128 <= int(code) < 128:
            table[int(code) + 128] = known.get(name, -1)
    return table[stored.astype(np.int16) + 128]


def classify(
    outcome, admitted, *, max_z, t_end, integrated, z_final, t_max, limits_active, sampled=False
):
    """The label code (place in :data:`LABELS`) of each disagreeing state.

    Args:
        outcome: :class:`vhip_jax.core.outcomes.Outcome` codes, one per state.
        admitted: whether the closed form admits the state (else the map balances it).
        max_z: largest CoM height of its path [m] (NaN where not integrated).
        t_end: time its outcome was decided [s].
        integrated: whether it was integrated (an inferred state is unexplained).
        z_final: the final height [m]; t_max: the horizon [s] (None: a TIMEOUT is at it).
        limits_active: whether the file was swept under ``[limits]``.
        sampled: whether the laws were sampled at a control rate.
    """
    outcome = np.asarray(outcome)
    failed = np.asarray(admitted, bool) & (outcome != Outcome.BALANCED)
    evidence = failed & np.asarray(integrated, bool)
    climbed = np.asarray(max_z, float) > CLIMB_FACTOR * z_final
    timeout = outcome == Outcome.TIMEOUT
    if t_max is not None:
        timeout &= np.asarray(t_end, float) >= t_max * (1.0 - HORIZON_TIME_TOLERANCE)
    holds = {
        LIMITS: evidence & limits_active & np.isin(outcome, [int(o) for o in LIMIT_OUTCOMES]),
        SINGULAR: evidence & (outcome == Outcome.SINGULAR) & climbed,
        HORIZON: evidence & (timeout | climbed),
        SAMPLED: evidence & sampled,
    }
    codes = np.full(outcome.shape, LABELS.index(UNEXPLAINED), np.int8)
    for reason in reversed(REASONS):  # the first of the order written last, so it wins
        codes[holds[reason]] = LABELS.index(reason)
    return codes


def reasons_text(counts: dict, unexplained: int, inferred: int = 0) -> str:
    """``"12,003 explained (singular after a climb 3,188, beyond the horizon 8,815),
    6,174 unexplained (6,174 of them inferred: no trajectory)"`` from
    :meth:`DisagreementReasons.counts`, the unexplained count and how many disagreeing
    states were inferred (every one of them unexplained)."""
    explained = sum(counts.values())
    parts = [f"{REASON_WORDS[r]} {counts[r]:,}" for r in REASONS if counts.get(r)]
    text = f"{explained:,} explained" + (f" ({', '.join(parts)})" if parts else "")
    text += f", {unexplained:,} unexplained"
    if inferred:
        text += f" ({inferred:,} of them inferred: no trajectory)"
    return text


def reasons_legend(inferred: bool = False) -> str:
    """One sentence saying what each label means (:data:`REASON_MEANINGS`); with
    ``inferred`` (some outcomes were inferred), what that makes of an inferred state."""
    meanings = "; ".join(f"{REASON_WORDS[label]}: {REASON_MEANINGS[label]}" for label in LABELS)
    return (
        "Reasons, from each disagreeing state's own trajectory: "
        + meanings
        + (INFERRED_MEANING if inferred else "")
        + "."
    )


def _integrated(data, flat) -> np.ndarray:
    """Whether each state of ``flat`` was integrated (every state of a full sweep)."""
    index = getattr(data.fields, "integrated_index", lambda: None)()
    if index is None:
        return np.ones(len(flat), bool)
    return np.isin(flat, index)


def _sampled(result) -> bool:
    """Whether the file's laws were sampled at a control rate (root ``control_rate``)."""
    return result.attrs.get("control_rate") is not None


def _t_max(result) -> float | None:
    """The solver's horizon [s] from the file's settings, None where it lacks it."""
    value = result.attrs.get("t_max")
    return None if value is None else float(value)
