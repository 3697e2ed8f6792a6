"""The progress bar of a sweep: states done, states per second, ETA."""

from tqdm import tqdm


def state_bar(total: int, progress: bool, description: str) -> tqdm:
    """A bar counting states (``total`` of them; 0: grown as work is known), hidden when
    ``progress`` is False."""
    return tqdm(
        total=total,
        unit="state",
        unit_scale=True,
        disable=not progress,
        desc=description,
        dynamic_ncols=True,
        smoothing=0.1,
    )
