"""The words of figures' legends for a file's controllers and closed forms: a law by its
display name (``Controller.display_name``, e.g. ``"clipped orbital energy"``), a closed
form by its equation number and what it is (``ClosedForm.legend``), never a registry key."""

from vhip_jax.controllers import display_name


def law_words(name: str) -> str:
    """Controller ``name`` (a result file's group name) in words: the built-in law's
    display name, else the name with spaces for underscores (a plug-in's)."""
    return display_name(name)


def disagree_head(name: str, form) -> str:
    """``"orbital energy vs (25) disagree"``: the head of a disagreement's legend entries
    for controller ``name`` and its closed form ``form`` (a ``ClosedForm``)."""
    return f"{law_words(name)} vs {form.equation} disagree"
