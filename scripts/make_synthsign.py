#!/usr/bin/env python3
"""Thin wrapper of :mod:`robostar.make_synthsign` (also ``robostar make-synthsign``)."""

import sys

from robostar.make_synthsign import main

if __name__ == "__main__":
    sys.exit(main())
