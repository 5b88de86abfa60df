"""Experiments: the interaction episodes, and one module per paper section or study
(Table I's single objects, sweeps, label noise, wandering, sim-to-real, the perception study)."""
