#!/usr/bin/env python3
"""Thin wrapper of :mod:`robostar.evaluate` (also ``robostar evaluate``)."""

import sys

from robostar.evaluate import main

if __name__ == "__main__":
    sys.exit(main())
