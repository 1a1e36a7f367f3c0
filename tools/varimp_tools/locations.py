"""Where every tool finds the programs and the data it runs with, by one rule, so nothing depends on
where this source file happens to lie:
1. VARIMP_PREFIX=<prefix>: an install (make install PREFIX=<prefix>): programs in <prefix>/bin, data in
   <prefix>/share/varimp/ (varimp.dbc, scenes/, configs/, models/).
2. else the source checkout this package was installed from (pip install -e tools/, what make does):
   build/bin, firmware/protocol/varimp.dbc, sim_plant/scenes, firmware/app/configs, sim_plant/models.
3. else the Python environment's prefix laid out as in 1 (the package installed beside the programs).
VARIMP_BIN_DIR moves the programs alone (the sanitizer build's, build/asan/bin). Every path can also be
given by the tool's own flag."""

import os
import pathlib
import sys

_CHECKOUT = pathlib.Path(__file__).resolve().parents[2]
_INSTALLED = {"dbc": "varimp.dbc", "scenes": "scenes", "configs": "configs", "models": "models"}
_IN_CHECKOUT = {
    "dbc": "firmware/protocol/varimp.dbc",
    "scenes": "sim_plant/scenes",
    "configs": "firmware/app/configs",
    "models": "sim_plant/models",
}


def _prefix():
    """The install prefix in use, or None for the source checkout."""
    if os.environ.get("VARIMP_PREFIX"):
        return pathlib.Path(os.environ["VARIMP_PREFIX"])
    if (_CHECKOUT / "firmware" / "protocol" / "varimp.dbc").is_file():
        return None
    return pathlib.Path(sys.prefix)


def data(what):
    """Path of "dbc", "scenes", "configs" or "models"."""
    prefix = _prefix()
    return prefix / "share" / "varimp" / _INSTALLED[what] if prefix else _CHECKOUT / _IN_CHECKOUT[what]


def bin_dir():
    if os.environ.get("VARIMP_BIN_DIR"):
        return pathlib.Path(os.environ["VARIMP_BIN_DIR"])
    prefix = _prefix()
    return prefix / "bin" if prefix else _CHECKOUT / "build" / "bin"


def library(name):
    """Path of one of the C shared libraries (varimp_robot_link): build/lib in the checkout, else PREFIX/lib."""
    prefix = _prefix()
    return (prefix / "lib" if prefix else _CHECKOUT / "build" / "lib") / f"lib{name}.so"


def program(name):
    """Path of one of the C programs (varimp_plant, varimp_ctrl, varimp_math, varimp_canprobe)."""
    return bin_dir() / name


def where():
    """The rule in use, as text for an error message."""
    prefix = _prefix()
    how = (
        "VARIMP_PREFIX" if os.environ.get("VARIMP_PREFIX") else "the Python prefix" if prefix else "the source checkout"
    )
    return f"{prefix or _CHECKOUT} ({how}; set VARIMP_PREFIX to an install prefix)"
