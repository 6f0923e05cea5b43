#!/usr/bin/env python3
"""Thin wrapper of :mod:`robostar.demo` (also ``robostar demo``)."""

import sys

from robostar.demo import main

if __name__ == "__main__":
    sys.exit(main())
