#!/usr/bin/env python3
"""Thin wrapper of :mod:`robostar.train_generator` (also ``robostar train-generator``)."""

import sys

from robostar.train_generator import main

if __name__ == "__main__":
    sys.exit(main())
