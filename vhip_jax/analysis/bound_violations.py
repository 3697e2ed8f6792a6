"""Closed forms that are bounds, not one law's region (``ClosedForm.bound``): the union of
(7) shifted over the foot, ``constant_cop_bound``, is the outer bound of every law that
holds its centre of pressure still. A law of that class balances nothing outside it; a
balanced state outside is a violation (a wrong map, or a law that is not of the class)."""

import numpy as np

from vhip_jax.controllers import CONTROLLERS


def holds_cop_still(result, name: str) -> bool | None:
    """Whether controller ``name`` of ``result`` holds its CoP still: a built-in law
    without ``cop`` (the ankle) or with ``constant_cop``; None for a plug-in (its law is
    not known from the file)."""
    law = CONTROLLERS.get(result.controller(name).reference)
    if law is None:
        return None
    return law.cop is None or law.constant_cop


def bound_forms(result) -> list:
    """The names of the bound closed forms the file holds, in its order."""
    return [n for n, form in result.closed_forms.items() if form.bound]


def bound_violations(result, name: str) -> dict:
    """Per bound closed form of the file, how many computed states controller ``name``
    balances outside it (an int), for a law that holds its CoP still; an empty dict for
    any other law, or a file without bounds."""
    forms = bound_forms(result)
    if not forms or not holds_cop_still(result, name):
        return {}
    data = result.controller(name)
    balanced = data["balanced"].astype(bool) & data.computed
    return {form: int(np.sum(balanced & ~result.closed_form[form].astype(bool))) for form in forms}
