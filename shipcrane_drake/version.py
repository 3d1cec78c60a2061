"""The package version (read by pyproject.toml and printed by the CLI and the report)."""

__version__ = "0.1.0"
