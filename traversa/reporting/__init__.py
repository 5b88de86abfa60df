"""Reporting: the figures and tables of the notebooks, the verdicts beside the paper, and
README's generated blocks."""
