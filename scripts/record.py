#!/usr/bin/env python3
"""Thin wrapper of :mod:`robostar.record` (also ``robostar record``)."""

import sys

from robostar.record import main

if __name__ == "__main__":
    sys.exit(main())
