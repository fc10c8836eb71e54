#!/usr/bin/env python3
"""The README's main job: the default soft-shadow comparison (see scripts/compare.py)."""
import sys

from compare import main

if __name__ == "__main__":
    import checkout

    sys.exit(checkout.run(main, sys.argv[1:]))
