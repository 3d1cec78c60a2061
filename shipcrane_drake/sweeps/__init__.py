"""Sweeps and Monte Carlo: a spec of parameters and a design, run as points through the engine."""
