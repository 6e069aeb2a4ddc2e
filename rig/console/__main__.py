"""``python -m rig.console COMMAND ...``: the ``tmpd`` command."""
import sys

from rig.console import main

sys.exit(main())
