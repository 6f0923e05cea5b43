#!/usr/bin/env python3
"""Thin wrapper of :mod:`robostar.train_tokenizer` (also ``robostar train-tokenizer``)."""

import sys

from robostar.train_tokenizer import main

if __name__ == "__main__":
    sys.exit(main())
