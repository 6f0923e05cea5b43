"""robostar_generator: text -> multi-scale part-wise FSQ sign tokens, what the product runs.

- ``node.py`` (the ROS shell), ``service.py`` (one sentence at a time, newest wins),
  ``token_stream.py`` (a sentence as a stream of token pyramids), ``spelling.py`` (which
  words are fingerspelled, and when), ``sign_check.py`` (every dictionary word signed,
  opt-in), ``assets.py`` (the embedded default);
- ``model/``: the next-scale autoregressive generator (inference and its network);
- ``tokenizer/``: the part-wise FSQ tokenizer (encode / decode, the token pyramid, streaming
  decode).

Training, data, evaluation and baselines live beside it (``robostar_training``,
``robostar_data``, ``robostar_eval``, ``robostar_baselines``); nothing here imports them.
"""

__all__: list[str] = []
