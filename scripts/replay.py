#!/usr/bin/env python3
"""Thin wrapper of :mod:`robostar.replay` (also ``robostar replay``)."""

import sys

from robostar.replay import main

if __name__ == "__main__":
    sys.exit(main())
