"""``python -m tmpd.rig.console COMMAND ...``: the ``tmpd`` command."""
import sys

from tmpd.rig.console import main

sys.exit(main())
