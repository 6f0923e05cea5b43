#!/usr/bin/env python3
"""Thin wrapper of :mod:`robostar.launch` (also ``robostar launch``)."""

import sys

from robostar.launch import main

if __name__ == "__main__":
    sys.exit(main())
