"""``python -m rig.campaign FILE ...``: the ``tmpd campaign`` command on its own."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
