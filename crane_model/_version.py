"""The package's version, on the ground floor: every layer may import it (pyproject.toml states the same)."""

__version__ = "0.1.0"
