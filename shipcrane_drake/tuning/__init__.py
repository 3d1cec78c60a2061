"""``shipcrane gains tune``: gains searched to hold every target under model error (tuning/tune.py)."""
