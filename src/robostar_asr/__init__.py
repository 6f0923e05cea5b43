"""robostar_asr: speech -> text (embedded pocketsphinx default, Granite Speech backend)."""

__all__: list[str] = []
