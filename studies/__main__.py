"""``python -m arcsec.studies NAME [--set KEY=VALUE] [--json] [--out DIR]``: ``arcsec run NAME``."""

import sys

from arcsec.cli import main

sys.exit(main(["run", *sys.argv[1:]]))
