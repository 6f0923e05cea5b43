"""The generator node's token stream: chunks grow, end complete, equal batch generation."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

pytest.importorskip("rclpy")

from robostar_generator.model import SignGenerator
from robostar_generator.token_stream import token_stream
from tests.models import tiny_generator_checkpoint

TEXT = "my brother likes coffee"


@pytest.fixture(scope="module")
def generator(tmp_path_factory: pytest.TempPathFactory) -> SignGenerator:
    return SignGenerator.load(tiny_generator_checkpoint(tmp_path_factory.mktemp("g") / "gen"))


def test_stream_equals_batch_generation_and_max_length_caps(generator: SignGenerator) -> None:
    [free] = list(token_stream(generator, TEXT, stream=False))
    assert free.complete
    L = free.finest_length - 1  # force the cap, so the length is known
    assert L >= 2, "the test model predicts too short a sentence"
    chunks = list(token_stream(generator, TEXT, max_length=L, chunk_tokens=2))
    assert [c.finest_available for c in chunks] == [*range(2, L, 2), L]
    assert chunks[-1].complete and not any(c.complete for c in chunks[:-1])
    assert chunks[-1].scale_lengths == tuple(max(1, -(-L // d)) for d in (8, 4, 2, 1))
    for c in chunks:  # wavefront decoding: the coarse scales grow along with the finest
        assert len(c.tokens["body"]) == sum(c.present) and c.present[-1] == c.finest_available
    assert sum(chunks[0].present[:-1]) < sum(chunks[0].scale_lengths[:-1])  # prefixes first
    assert all(
        all(a <= b for a, b in zip(x.present, y.present, strict=True))
        for x, y in itertools.pairwise(chunks)
    )
    assert chunks[-1].present == chunks[-1].scale_lengths  # the last message holds everything
    [g] = generator.generate([TEXT], lengths=[L])
    for m, scale in enumerate(g.scales):
        for p in scale:
            np.testing.assert_array_equal(chunks[-1].scale(m)[p], scale[p])


def test_node_sampling_parameters_override_only_what_is_set() -> None:
    from robostar_generator.model import Sampling
    from robostar_generator.token_stream import override_sampling

    tuned = Sampling(guidance=2.0)
    kept = override_sampling(tuned, guidance=-1.0, temperature=-1.0, top_k=-1, seed=-1)
    assert kept == tuned
    greedy = override_sampling(tuned, guidance=1.0, temperature=-1.0, top_k=-1, seed=-1)
    assert greedy.greedy
    hot = override_sampling(tuned, guidance=-1.0, temperature=0.7, top_k=20, seed=3)
    assert hot == Sampling(temperature=0.7, top_k=20, guidance=2.0, seed=3)
    with pytest.raises(ValueError, match="guidance > 0"):
        override_sampling(tuned, guidance=0.0, temperature=-1.0, top_k=-1, seed=-1)
