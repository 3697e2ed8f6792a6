"""Workflows that combine sweeps, analysis and figures: the paper and the family reports."""
