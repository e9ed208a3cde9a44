"""The version of dpexp (a leaf: imports nothing, so every layer can name the version it writes)."""

__version__ = "0.1.0"
