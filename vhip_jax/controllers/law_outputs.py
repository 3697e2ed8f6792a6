"""A user's law checked by tracing, and its outputs cast to the sweep's float dtype.

A plug-in's functions may return what Python and numpy make easy: ``1``, ``x > 0``, a 0-d
array, a float32 value in a float64 sweep. The solver carries one float dtype through its
loop, so :func:`checked_law` traces every function once under ``jax.vmap`` in float64 and
float32 (no numbers computed), refuses in one line what cannot be a real number per state
(a complex value, an array per state), and wraps each function so that its output takes
the dtype of the state it was given. A function that already returns that dtype is traced
to the same program as before (a cast to its own dtype is no operation).
"""

import dataclasses
import functools

from vhip_jax.controllers.controller import Controller
from vhip_jax.core.errors import ConfigError

#: The functions of a law that take ``(state, params)``, with their units in words.
STATE_FUNCTIONS = {
    "command": "u [1/s^2]",
    "singularity_margin": "a margin [-]",
    "cop": "a centre of pressure [m]",
}


def checked_law(controller: Controller, where: str) -> Controller:
    """``controller`` traced (a one-line :class:`ConfigError` naming ``where`` if a function
    fails to trace or returns anything but one real number per state), with every output
    cast to the float dtype of its input."""
    import jax

    with jax.enable_x64(True):  # float64 in this thread only
        _check_traceable(controller, where)
    casts = {
        name: _cast_like_state(getattr(controller, name))
        for name in STATE_FUNCTIONS
        if getattr(controller, name) is not None
    }
    return dataclasses.replace(
        controller, balance_height=_cast_like_height(controller.balance_height), **casts
    )


def _cast_like_state(function):
    """``function(state, params)`` with its output in the dtype of ``state``."""

    @functools.wraps(function)  # keeps __module__: the plug-in's source hash follows it
    def cast(state, params):
        import jax.numpy as jnp

        return jnp.asarray(function(state, params), dtype=jnp.result_type(state))

    return cast


def _cast_like_height(function):
    """``balance_height(params)`` with its output in the float dtype of ``params``."""

    @functools.wraps(function)
    def cast(params):
        import jax.numpy as jnp

        return jnp.asarray(function(params), dtype=jnp.result_type(params.z_final, float))

    return cast


def _check_traceable(controller: Controller, where: str) -> None:
    import jax
    import jax.numpy as jnp

    from vhip_jax.core.model import ControlParameters

    for dtype in (jnp.float64, jnp.float32):
        states = jax.ShapeDtypeStruct((8, 4), dtype)
        scalar = jax.ShapeDtypeStruct((8,), dtype)

        def every_function(state, g, z_final, z0):
            params = ControlParameters(g, z_final, z0)
            outputs = {"balance_height": controller.balance_height(params)}
            for name in STATE_FUNCTIONS:
                function = getattr(controller, name)
                if function is not None:
                    outputs[name] = function(state, params)
            return outputs  # vmap broadcasts one that does not depend on the state

        try:
            outputs = jax.eval_shape(jax.vmap(every_function), states, scalar, scalar, scalar)
        except Exception as error:  # anything the user's code raises while tracing
            message = str(error).strip().splitlines()[0] if str(error).strip() else ""
            raise ConfigError(
                f"controller {where!r}: its functions fail to trace under jax.vmap in "
                f"{jnp.dtype(dtype).name}: {type(error).__name__}: {message}"
            ) from None
        for name, output in outputs.items():
            what = STATE_FUNCTIONS.get(name, "a height [m]")
            if output.dtype.kind not in "biuf":
                raise ConfigError(
                    f"controller {where!r}: {name} returned {output.dtype.name} values; it "
                    f"must return one real number per state ({what})"
                )
            if output.shape != (8,):
                raise ConfigError(
                    f"controller {where!r}: {name} must return one number per state "
                    f"({what}), got shape {output.shape[1:]} for one state"
                )
