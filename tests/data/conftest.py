import pytest

from robostar_data.synth import SynthSign


@pytest.fixture(scope="session")
def small_corpus() -> SynthSign:
    return SynthSign(seed=0, n_sentences=120, n_oov=6, instances_per_word=2)
