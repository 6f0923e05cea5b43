"""Domain text: the sentences and words a domain language model is built from.

The speech stage knows no corpus. Whoever knows the domain (the app, for SynthSign: ``robostar
.domain``) writes a :class:`DomainText` file; the ASR node reads it (parameter ``domain``) and
:func:`robostar_asr.adapted.default_adapted_model` builds or reuses the LM, keyed by a hash of
the text itself.

File format (UTF-8 JSON)::

    {"sentences": ["i want water", ...],   # LM training text, one sentence per entry
     "words": ["apple", ...],              # vocabulary beyond the sentences' (may be empty)
     "names": ["zoe", ...],                # proper names: capitalised in the published text
     "provenance": {...}}                  # free-form, recorded in the model's meta.json
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from robostar_asr.exceptions import DomainTextError

__all__ = ["DomainText"]


@dataclass(frozen=True)
class DomainText:
    """Sentences and extra words of a domain, with where they came from."""

    sentences: tuple[str, ...]
    words: tuple[str, ...] = ()
    provenance: dict[str, Any] = field(default_factory=dict)
    names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not any(s.strip() for s in self.sentences):
            raise DomainTextError("a domain text needs at least one non-empty sentence")

    def save(self, path: str | Path) -> Path:
        """Write the file atomically (a reader never sees half of it); returns ``path``."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        payload = {
            "sentences": list(self.sentences),
            "words": list(self.words),
            "names": list(self.names),
            "provenance": self.provenance,
        }
        tmp.write_text(json.dumps(payload, ensure_ascii=False) + "\n", encoding="utf-8")
        tmp.replace(path)
        return path

    @classmethod
    def load(cls, path: str | Path) -> DomainText:
        """Read a domain file.

        Raises:
            DomainTextError: missing or unreadable file, not the format above, no sentence.
        """
        path = Path(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise DomainTextError(f"domain text file {str(path)!r} does not exist") from None
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise DomainTextError(f"cannot read domain text {str(path)!r}: {exc}") from None
        ok = (
            isinstance(data, dict)
            and isinstance(data.get("sentences"), list)
            and all(isinstance(s, str) for s in data["sentences"])
            and all(isinstance(w, str) for w in data.get("words", []))
            and all(isinstance(n, str) for n in data.get("names", []))
            and isinstance(data.get("provenance", {}), dict)
        )
        if not ok:
            raise DomainTextError(
                f"{str(path)!r} is not a domain text file: expected JSON with a list of strings "
                "'sentences', optional 'words', 'names' and 'provenance'"
            )
        return cls(
            tuple(data["sentences"]),
            tuple(data.get("words", ())),
            data.get("provenance", {}),
            tuple(data.get("names", ())),
        )
