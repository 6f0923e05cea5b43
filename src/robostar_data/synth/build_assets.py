"""Regenerate SynthSign's shipped assets and print the fingerspelling fit errors as JSON.

``python -m robostar_data.synth.build_assets`` rewrites

* ``robostar_core/assets/fingerspelling_ase.npz``: A-Z fitted from the installed
  spoken-to-signed lexicon (the core reads it: the fingerspeller of the product path);
* ``assets/inventory_seed0.json``: the distinct sign inventory of the lexicon (seed 0).

Run it after changing the lexicon, the phonology or the renderer (the tests compare both
files with a fresh computation).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from robostar_data.synth.alphabet_fit import SHIPPED_ALPHABET, fit_alphabet
from robostar_data.synth.corpus import SHIPPED_INVENTORY, write_shipped_inventory


def main(argv: list[str] | None = None) -> int:
    """Refit the alphabet, recompute the inventory, write both; print fit errors [mm]."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--lexicon-dir", type=Path, default=None, help="fingerspelling lexicon folder"
    )
    parser.add_argument("--alphabet-out", type=Path, default=SHIPPED_ALPHABET, help="alphabet npz")
    parser.add_argument(
        "--inventory-out", type=Path, default=SHIPPED_INVENTORY, help="inventory json"
    )
    args = parser.parse_args(argv)
    alphabet = fit_alphabet(args.lexicon_dir, progress=True)
    args.alphabet_out.parent.mkdir(parents=True, exist_ok=True)
    alphabet.save(args.alphabet_out)
    write_shipped_inventory(args.inventory_out)
    report = {
        "mean_rmse_mm": alphabet.mean_rmse_mm,
        "rmse_mm": alphabet.rmse_mm,
        "max_mm": alphabet.max_mm,
    }
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
