"""robostar: the application on top of the stages.

- ``cli``: the ``robostar`` command (text -> tokens -> motion -> robot, and every job below);
- ``launch``: the graph's assembly (which nodes, their parameters) and its launcher;
  ``supervisor`` starts, watches, respawns and stops the node processes;
- ``say``, ``record``, ``replay``, ``demo``: publishing a sentence, recording and replaying
  bags, the end-to-end demo;
- ``evaluate``, ``train_tokenizer``, ``train_generator``, ``make_synthsign``, ``transcribe``,
  ``ablate``: the offline jobs;
- ``plots``: the pictures (token pyramids, curves, tracking).

Each job is a module with ``main(argv)``; ``scripts/`` holds thin wrappers of the same names
(and the benchmarks), so the product runs from a wheel without the checkout.
"""

__all__: list[str] = []
