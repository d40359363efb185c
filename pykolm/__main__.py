"""``python -m pykolm``: the pykolm command line (see pykolm.cli)."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
