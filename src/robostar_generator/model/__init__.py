"""The next-scale autoregressive sign generator (paper sec. 3.2, appendix A.1-A.3).

- :class:`SignGenerator` (``sign_generator.py``): ``load`` / ``save``, ``generate`` ->
  :class:`Generation`, ``generate_stream`` -> :class:`TokenChunk`;
- :class:`NextScaleGenerator` (``next_scale.py``): the network and its losses;
- ``backbone.py`` (language backbones), ``decoder.py``, ``cross_scale.py``, ``length.py``,
  ``losses.py``, ``corruption.py`` (SC / GCC), ``retrieval.py`` (appendix A.2),
  ``cue_memory.py`` (retrieval cues as decoder memory), ``sampling.py`` (argmax, temperature,
  top-k, classifier-free guidance).
"""

from robostar_generator.model.backbone import (
    EncodedText,
    EncoderDecoderBackbone,
    LanguageBackbone,
    PretrainedEncoderBackbone,
    PromptTruncatedWarning,
    ScratchEncoderBackbone,
    build_backbone,
)
from robostar_generator.model.config import BackboneConfig, GeneratorConfig
from robostar_generator.model.corruption import ContextCorruption, schedule
from robostar_generator.model.cross_scale import CrossScaleContext, align, alignment_indices
from robostar_generator.model.exceptions import (
    BackboneError,
    CheckpointError,
    EmptyTextError,
    GeneratorConfigError,
    GeneratorError,
    LengthRangeError,
    TokenRangeError,
)
from robostar_generator.model.next_scale import (
    LossOutput,
    NextScaleGenerator,
    batch_scale_lengths,
)
from robostar_generator.model.objective import Objective
from robostar_generator.model.retrieval import RetrievedSign, SignRetriever, build_from_motions
from robostar_generator.model.sampling import Sampling
from robostar_generator.model.sign_generator import Generation, SignGenerator, TokenChunk

__all__ = [
    "BackboneConfig",
    "BackboneError",
    "CheckpointError",
    "ContextCorruption",
    "CrossScaleContext",
    "EmptyTextError",
    "EncodedText",
    "EncoderDecoderBackbone",
    "Generation",
    "GeneratorConfig",
    "GeneratorConfigError",
    "GeneratorError",
    "LanguageBackbone",
    "LengthRangeError",
    "LossOutput",
    "NextScaleGenerator",
    "Objective",
    "PretrainedEncoderBackbone",
    "PromptTruncatedWarning",
    "RetrievedSign",
    "Sampling",
    "ScratchEncoderBackbone",
    "SignGenerator",
    "SignRetriever",
    "TokenChunk",
    "TokenRangeError",
    "align",
    "alignment_indices",
    "batch_scale_lengths",
    "build_backbone",
    "build_from_motions",
    "schedule",
]
