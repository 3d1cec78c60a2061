"""Figures of the thesis reproduced from the package's results (matplotlib, no pyplot state)."""
