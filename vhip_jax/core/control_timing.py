"""When a balance law acts: continuously, or sampled at a control rate with a delay
(``[controllers] rate`` and ``delay``; digital control, see ``docs/digital.md``).

This module imports no array library (configs and result files name it).
"""

from typing import NamedTuple


class ControlTiming(NamedTuple):
    """The timing of the control law.

    Attributes:
        rate: samples per second [Hz] at which the law is evaluated and its outputs held;
            None: the law acts continuously.
        delay: whole samples [-] between the state the law reads and the sample at which
            its command starts to act (0 without ``rate``).
    """

    rate: float | None = None
    delay: int = 0

    @property
    def continuous(self) -> bool:
        return self.rate is None

    @property
    def period(self) -> float | None:
        """The sample period ``1 / rate`` [s], or None."""
        return None if self.rate is None else 1.0 / self.rate

    def describe(self) -> str:
        """``"continuous"``, or e.g. ``"sampled at 1,000 Hz (1 ms), delay 1 sample (1 ms)"``."""
        if self.rate is None:
            return "continuous"
        text = f"sampled at {self.rate:,.6g} Hz ({_duration(self.period)})"
        if self.delay:
            plural = "" if self.delay == 1 else "s"
            text += f", delay {self.delay} sample{plural} ({_duration(self.delay * self.period)})"
        return text


def _duration(seconds: float) -> str:
    """``"1 ms"``, ``"50 ms"``, ``"50 us"``, ``"0.2 s"``."""
    if seconds >= 0.1:
        return f"{seconds:.4g} s"
    if seconds >= 1e-4:
        return f"{seconds * 1e3:.4g} ms"
    return f"{seconds * 1e6:.4g} us"
