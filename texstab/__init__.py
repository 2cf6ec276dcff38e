"""texstab: nonlinear stability of small rotors on textured hydrodynamic journal bearings."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("texstab")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"
