"""The package version, in a module of its own: low layers read it without importing the
package (and numba) through ``bladestrike/__init__.py``; pyproject.toml reads it too."""

__version__ = "0.1.0"
