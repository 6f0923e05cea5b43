"""robostar_generator: text -> multi-scale part-wise FSQ sign tokens -> 133-D SMPL-X motion.

Sub-packages (each importable on its own; torch is imported only where a model needs it):

- ``motion``: the one motion format (133-D SMPL-X layout, ``Motion``, normalisation, FK);
- ``data``: How2Sign / dictionary loaders and the embedded SynthSign corpus;
- ``tokenizer``: part-wise FSQ (and VQ-VAE) tokenizers and the token pyramid;
- ``model``: the next-scale autoregressive generator;
- ``eval``: geometric, dynamics and back-translation metrics.
"""

__all__: list[str] = []
