"""Sweeps: specs, designs and the statistics of a finished sweep folder."""
