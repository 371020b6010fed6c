"""The installed package's version, or the checkout's when it is not installed."""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

try:
    __version__ = _version("raymarch")
except PackageNotFoundError:  # running from a checkout that is not installed
    __version__ = "0.1.0"
