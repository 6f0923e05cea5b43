"""robostar_asr: speech -> text (embedded pocketsphinx default, Granite Speech backend).

Functional core (no ROS, no torch for the default backend):

- ``audio``: files, int16/float, mixdown, polyphase resampling to 16 kHz (also streaming);
- ``endpoint``: voice-activity endpointing of a continuous stream;
- ``recognizer``: the ``Recognizer`` / ``StreamingRecognizer`` protocols, ``Transcript``;
- ``pocketsphinx_backend``: ``PocketsphinxRecognizer`` (generic or domain-adapted LM);
- ``granite``: ``GraniteSpeechRecognizer`` (transformers; torch imported lazily);
- ``lm`` / ``lexicon`` / ``adapted``: the Kneser-Ney LM, pronunciations, the cached model;
- ``choice``: both LMs on every utterance, the better transcript chosen by a calibrated model;
- ``acoustic``: speaker adaptation of the acoustic model (MAP / MLLR, sphinxtrain);
- ``stream``: endpointing + streaming recognition (the node's core); ``sources``: inputs.

``node`` is the thin rclpy shell (``python -m robostar_asr.node``).
"""

from robostar_asr.audio import SAMPLE_RATE, as_float_mono, load_audio, resample
from robostar_asr.backends import build_recognizer
from robostar_asr.choice import ChoiceModel, ChoosingRecognizer
from robostar_asr.endpoint import Endpointer, EndpointerConfig, Utterance, segment
from robostar_asr.exceptions import AsrError
from robostar_asr.granite import GraniteSpeechRecognizer
from robostar_asr.pocketsphinx_backend import PocketsphinxRecognizer
from robostar_asr.recognizer import Recognizer, StreamingRecognizer, Timing, Transcript
from robostar_asr.stream import StreamResult, StreamTranscriber

__all__ = [
    "SAMPLE_RATE",
    "AsrError",
    "ChoiceModel",
    "ChoosingRecognizer",
    "Endpointer",
    "EndpointerConfig",
    "GraniteSpeechRecognizer",
    "PocketsphinxRecognizer",
    "Recognizer",
    "StreamResult",
    "StreamTranscriber",
    "StreamingRecognizer",
    "Timing",
    "Transcript",
    "Utterance",
    "as_float_mono",
    "build_recognizer",
    "load_audio",
    "resample",
    "segment",
]
