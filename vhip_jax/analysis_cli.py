"""``vhip-roa compare`` and ``vhip-roa threshold`` (registered on the main parser)."""


def add_analysis_commands(subparsers) -> None:
    """Add the analysis subcommands to the ``vhip-roa`` subparsers."""
