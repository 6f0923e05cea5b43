#!/usr/bin/env python3
"""Thin wrapper of :mod:`robostar.transcribe` (also ``robostar transcribe``)."""

import sys

from robostar.transcribe import main

if __name__ == "__main__":
    sys.exit(main())
