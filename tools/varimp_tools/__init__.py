"""varimp tools: protocol, bus load, teaching, experiments. Run each module with --help."""

import argparse
import pathlib
from importlib import metadata

try:
    __version__ = metadata.version("varimp-tools")
except metadata.PackageNotFoundError:  # run from the source tree without the package installed
    __version__ = (pathlib.Path(__file__).resolve().parents[1] / "VERSION").read_text().strip()


def add_version(ap: argparse.ArgumentParser):
    """--version on a tool's parser: the one version of varimp (tools/VERSION, also the C programs')."""
    ap.add_argument("--version", action="version", version=f"%(prog)s {__version__} (varimp)")
    return ap
