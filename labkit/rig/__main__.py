"""``python -m labkit.rig ...``: the same as ``labkit rig ...`` (see :mod:`labkit.cli`)."""

import sys

from labkit.cli import main

sys.exit(main(["rig", *sys.argv[1:]]))
