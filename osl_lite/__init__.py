"""osl-lite: a lightweight odor source localization controller for small robots."""

__version__ = "0.1.0"
