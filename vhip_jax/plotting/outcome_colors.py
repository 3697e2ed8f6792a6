"""The colour of each outcome, apart from :mod:`vhip_jax.plotting.style` so that notebook
plots (:func:`vhip_jax.plot_outcomes`) use them without selecting the Agg backend."""

from vhip_jax.core.outcomes import NOT_COMPUTED, NOT_COMPUTED_NAME, Outcome

#: Colour of each outcome code and of states not computed yet.
OUTCOME_COLORS = {
    NOT_COMPUTED: "white",
    Outcome.BALANCED: "tab:green",
    Outcome.PULLED: "tab:red",
    Outcome.DIVERGED: "tab:orange",
    Outcome.PASSED_FOOT: "tab:purple",
    Outcome.FELL: "tab:brown",
    Outcome.SINGULAR: "black",
    Outcome.TIMEOUT: "tab:gray",
    Outcome.SOLVER_FAILED: "tab:pink",
    Outcome.FORCE_LIMIT: "tab:olive",
    Outcome.LEG_LENGTH_LIMIT: "tab:cyan",
    Outcome.SLIPPED: "gold",
}
#: The same colours by outcome name (``NOT_COMPUTED`` included), for files whose codes
#: differ.
OUTCOME_COLORS_BY_NAME = {
    (NOT_COMPUTED_NAME if code == NOT_COMPUTED else Outcome(code).name): color
    for code, color in OUTCOME_COLORS.items()
}
#: Colours of outcome names this version does not know, in turn.
OTHER_OUTCOME_COLORS = ("#8c6d31", "#e7969c", "#7b4173", "#393b79", "#637939")
