#!/usr/bin/env python3
"""Thin wrapper of :mod:`robostar.ablate` (also ``robostar ablate``)."""

import sys

from robostar.ablate import main

if __name__ == "__main__":
    sys.exit(main())
