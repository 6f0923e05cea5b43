#!/usr/bin/env python3
"""Thin wrapper of :mod:`robostar.say` (also ``robostar say``)."""

import sys

from robostar.say import main

if __name__ == "__main__":
    sys.exit(main())
