#!/usr/bin/env python3
"""Thin wrapper of :mod:`robostar_sim.fake_g1`."""

import sys

from robostar_sim.fake_g1 import main

if __name__ == "__main__":
    sys.exit(main())
