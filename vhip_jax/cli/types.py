"""Argument types of the ``vhip-roa`` subcommands: every string the CLI parses, here.

Each is an argparse ``type=`` callable (raising ``ArgumentTypeError``, which argparse turns
into a usage message) or a parser of repeated values raising :class:`UsageError`.
"""

import argparse
import math
import re
import tomllib

from vhip_jax.core.errors import UsageError
from vhip_jax.core.grid import AXIS_NAMES

#: A comma-separated list of numbers whose first one is negative, e.g. ``-0.3,1,0.8,0``:
#: read as a value, not as an option (argparse only knows plain negative numbers).
NEGATIVE_VALUES = re.compile(r"^-\d*\.?\d+(e[-+]?\d+)?(,[-+]?\d*\.?\d*(e[-+]?\d+)?)*$", re.I)
#: A negative number, or a range ``A:B`` whose first end is negative, e.g. ``-0.1:0.1``
#: (``--xlim``): read as a value, not as an option.
NEGATIVE_RANGE = re.compile(r"^-\d*\.?\d+(e[-+]?\d+)?(:[-+]?\d*\.?\d*(e[-+]?\d+)?)?$", re.I)


def finite_float(text: str) -> float:
    """A finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} must be finite")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return value


def positive_int(text: str) -> int:
    """An integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 1")
    return value


def float_list(text: str) -> list[float]:
    """``"-0.4,-0.2"`` -> ``[-0.4, -0.2]``: comma-separated finite numbers."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise UsageError(f"{text!r}: expected comma-separated numbers, e.g. -0.4,-0.2") from None
    if not all(math.isfinite(v) for v in values):
        raise UsageError(f"{text!r}: values must be finite")
    return values


def parse_fix(items) -> dict:
    """``["z0=1.0", "zd0=0"]`` -> ``{"z0": 1.0, "zd0": 0.0}`` [m, m/s]."""
    fixed = {}
    for item in items or ():
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name or not text.strip():
            raise UsageError(f"--fix {item!r}: expected AXIS=VALUE, e.g. --fix z0=1.0")
        if name not in AXIS_NAMES:
            known = ", ".join(AXIS_NAMES)
            raise UsageError(f"--fix {item!r}: unknown axis {name!r}; axes: {known}")
        try:
            value = float(text)
        except ValueError:
            raise UsageError(f"--fix {item!r}: {text.strip()!r} is not a number") from None
        if not math.isfinite(value):
            raise UsageError(f"--fix {item!r}: the value must be finite")
        if name in fixed:
            raise UsageError(f"--fix {name} given twice")
        fixed[name] = value
    return fixed


def _number_pair(text: str, flag: str, example: str) -> tuple:
    """``"A:B"`` -> ``(A, B)``, two finite numbers; refused in one line naming ``flag``."""
    parts = text.split(":")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 2:
        raise UsageError(f"{flag} {text!r}: expected two numbers A:B, e.g. {flag} {example}")
    if not all(math.isfinite(v) for v in values):
        raise UsageError(f"{flag} {text!r}: both numbers must be finite")
    return values


def parse_limits(text: str, flag: str = "--xlim") -> tuple:
    """``"-0.1:0.1"`` -> ``(-0.1, 0.1)``: the low and high end of a figure's window on one
    axis, in the axis' unit [m or m/s]; refused unless low < high."""
    low, high = _number_pair(text, flag, "-0.1:0.1")
    if low >= high:
        raise UsageError(f"{flag} {text!r}: the window is empty, A must be smaller than B")
    return low, high


def parse_size(text: str) -> tuple:
    """``"4:3"`` -> ``(4.0, 3.0)``: a figure's width and height [in], both > 0."""
    width, height = _number_pair(text, "--size", "4:3")
    if width <= 0 or height <= 0:
        raise UsageError(f"--size {text!r}: width and height [in] must be > 0")
    return width, height


def parse_dpi(text: str) -> int:
    """``"300"`` -> ``300``: a resolution [dots per inch], a whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise UsageError(
            f"--dpi {text!r}: expected a whole number of dots per inch, e.g. 300"
        ) from None
    if value < 1:
        raise UsageError(f"--dpi {text!r}: must be >= 1")
    return value


def parse_axes(text: str) -> tuple:
    """``"x0,xd0"`` -> ``("x0", "xd0")``: the horizontal and vertical axes of a slice."""
    names = tuple(n.strip() for n in text.split(","))
    if len(names) != 2 or len(set(names)) != 2 or not set(names) <= set(AXIS_NAMES):
        raise UsageError(
            f"--axes {text!r}: expected two different axes out of {', '.join(AXIS_NAMES)}, "
            "e.g. --axes x0,xd0"
        )
    return names


def parse_state(text: str) -> tuple:
    """``"-0.3,1,0.8,0"`` -> ``(x0, z0, xd0, zd0)`` [m, m, m/s, m/s]."""
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 4 or not all(math.isfinite(v) for v in values):
        raise UsageError(
            f"--state {text!r}: expected four finite numbers x0,z0,xd0,zd0, e.g. -0.3,1,0.8,0"
        )
    return values


def parse_options(items) -> dict:
    """``["kp=40", "name='a'"]`` -> ``{"kp": 40, "name": "a"}``: a plug-in's options, each
    value read as a TOML value (as in a config's ``[controllers.options]`` table)."""
    options = {}
    for item in items or ():
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key.isidentifier():
            raise UsageError(f"--option {item!r}: expected NAME=VALUE, e.g. --option kp=40")
        try:
            options[key] = tomllib.loads(f"value = {text.strip()}")["value"]
        except tomllib.TOMLDecodeError:
            raise UsageError(
                f"--option {item!r}: {text.strip()!r} is not a TOML value (a number, true, "
                "false, or a quoted string)"
            ) from None
    return options


def parse_control_timing(rate_text, delay_text, rate=None, delay: int = 0) -> tuple:
    """``--rate R`` [Hz] and ``--delay D`` [samples] (texts, None where not given) over a
    config's ``rate`` (None: continuous) and ``delay`` -> ``(rate, delay)``; each checked by
    the settings table's own rows (``[controllers] rate`` and ``delay``), in one line naming
    the flag. ``--delay`` needs a rate: ``--rate`` or the config's."""
    from vhip_jax.sweep.settings_table import SETTINGS

    rows = {s.key: s for s in SETTINGS if s.section == "controllers"}
    if rate_text is not None:
        rate = rows["rate"].parse(_toml_value(rate_text, "--rate", "1000"), "--rate", {})
    if delay_text is not None:
        if rate is None:
            raise UsageError(
                f"--delay {delay_text} without --rate: a delay counts control samples; give "
                "the rate too (--rate 1000 for 1 kHz), or drop --delay for continuous control"
            )
        value = _toml_value(delay_text, "--delay", "1")
        delay = rows["delay"].parse(value, "--delay", {("settings", "control_rate"): rate})
    return rate, delay


def _toml_value(text: str, flag: str, example: str):
    """``text`` read as a TOML value (a number here, as the config's key would be)."""
    try:
        return tomllib.loads(f"value = {text.strip()}")["value"]
    except tomllib.TOMLDecodeError:
        raise UsageError(f"{flag} {text!r}: not a number, e.g. {flag} {example}") from None
