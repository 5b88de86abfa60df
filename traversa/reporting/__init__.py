"""Reporting: the figures and tables of the notebooks, the claims ledger that judges the
paper's claims (``claims``), and README's generated blocks."""
