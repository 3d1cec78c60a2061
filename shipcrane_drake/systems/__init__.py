"""The blocks of the thesis's control diagram, one Drake LeafSystem each."""
