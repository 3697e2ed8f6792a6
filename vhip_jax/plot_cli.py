"""``vhip-roa plot`` and ``vhip-roa plot-trajectory`` (registered on the main parser)."""


def add_plot_commands(subparsers) -> None:
    """Add the plotting subcommands to the ``vhip-roa`` subparsers."""
