import numpy as np
import pytest

from robostar_core.motion import layout
from robostar_core.motion.fk import BuiltinSkeleton
from robostar_data import CorpusConfigError, UnknownSplitError, UnknownWordError
from robostar_data.synth import HANDSHAPES, SPLITS, Signer, SynthSign
from robostar_data.synth import lexicon as lx
from robostar_data.synth.corpus import MIN_SIGN_DISTANCE
from robostar_data.synth.grammar import Grammar, gloss_string

FUNCTION_WORDS = {
    "the",
    "a",
    "is",
    "are",
    "am",
    "to",
    "do",
    "does",
    "did",
    "will",
    "at",
    "on",
    "in",
}


def test_lexicon_and_inventory_sizes(small_corpus):
    assert len(small_corpus.lexicon) >= 500
    assert len(set(small_corpus.lexicon)) == len(small_corpus.lexicon)
    assert len(HANDSHAPES) >= 20
    used = {s.handshape for s in small_corpus.signs.values()}
    assert len(used) >= 20
    hands = {s.hands for s in small_corpus.signs.values()}
    assert hands == {"one", "symmetric", "alternating", "base"}
    keys = [s.key() for s in small_corpus.signs.values()]
    assert len(set(keys)) == len(keys)


def test_every_pair_of_signs_is_distinct(small_corpus):
    D = small_corpus.sign_distances()
    assert D.min() >= MIN_SIGN_DISTANCE


def test_handshapes_are_distinct():
    sk = BuiltinSkeleton(hand_mean=False)
    x = np.zeros((len(HANDSHAPES), layout.DIM), np.float32)
    for i, h in enumerate(HANDSHAPES):
        x[i, layout.RIGHT_HAND] = h.pose("right")
    kp = sk.forward(x).hand_keypoints("right")
    d = np.linalg.norm(kp[:, None] - kp[None], axis=-1).max(-1)
    np.fill_diagonal(d, np.inf)
    assert d.min() > 0.015  # some keypoint moves by > 1.5 cm between any two handshapes


def test_splits_disjoint_and_unseen_combinations_of_seen_words(small_corpus):
    c = small_corpus
    texts = {s: set(c.sentences(s)) for s in SPLITS}
    for i, a in enumerate(SPLITS):
        for b in SPLITS[i + 1 :]:
            assert not texts[a] & texts[b], (a, b)
    glosses = {s: {g for g in c.glosses(s)} for s in ("train", "val", "test")}
    assert not glosses["train"] & glosses["test"]
    seen = {g for s in c.sentence_objects("train") for g in s.gloss}
    for split in ("val", "test"):
        assert c.sentences(split), split
        for s in c.sentence_objects(split):
            assert set(s.gloss) <= seen
    held = set(c.oov_words) | {f"fs-{n}" for n in c.oov_names}
    for split in ("train", "val", "test"):
        for s in c.sentence_objects(split):
            assert not set(s.gloss) & held
    assert len(c.sentences("oov")) == 6
    for s in c.sentence_objects("oov"):
        assert set(s.gloss) & held


def test_sentences_and_glosses(small_corpus):
    for s in small_corpus.sentence_objects("train"):
        assert 4 <= len(s.words) <= 20
        assert not FUNCTION_WORDS & set(s.gloss)
        for g in s.gloss:
            assert g.startswith("fs-") or g in small_corpus.signs


def test_gloss_mapping_rules():
    g = Grammar(np.random.default_rng(0))
    seen_topic = seen_wh = False
    for _ in range(400):
        s = g.sample()
        if s.template == "wh":
            assert s.gloss[-1] in lx.WH_WORDS and s.marker == "wh"
            seen_wh = True
        if s.template == "neg":
            assert s.gloss[s.neg_index] == "not"
        if s.words[0] in ("tomorrow", "today", "later", "soon") and s.template == "svo":
            assert s.gloss[0] == s.words[0]  # time first
            seen_topic = True
    assert seen_wh and seen_topic
    assert (
        gloss_string(["tomorrow", "we", "go", "school", "fs-anna"])
        == "TOMORROW WE GO SCHOOL FS-ANNA"
    )


def test_motions_format_lengths_and_text(small_corpus):
    ms = small_corpus.split("train")
    assert len(ms) == len(small_corpus.sentences("train"))
    for m, text in zip(ms, small_corpus.sentences("train"), strict=True):
        assert m.fps == 24.0 and m.text == text
        assert m.data.shape[1] == 133 and np.isfinite(m.data).all()
        assert 1.5 <= m.duration <= 14.0


def test_determinism_and_signer_variation(small_corpus):
    other = SynthSign(seed=0, n_sentences=120, n_oov=6)
    assert other.sentences("test") == small_corpus.sentences("test")
    np.testing.assert_array_equal(other.split("test")[0].data, small_corpus.split("test")[0].data)
    different = SynthSign(seed=1, n_sentences=120, n_oov=6)
    assert different.sentences("train") != small_corpus.sentences("train")
    gloss = small_corpus.sentence_objects("train")[0].gloss
    a = small_corpus.render_gloss(gloss, signer=Signer.sample(np.random.default_rng(1)))
    b = small_corpus.render_gloss(gloss, signer=Signer.sample(np.random.default_rng(2)))
    assert a.shape != b.shape or np.abs(a - b).max() > 0.05


def test_hands_stay_in_front_of_the_body(small_corpus):
    data = np.concatenate([m.data for m in small_corpus.split("val")])
    fk = BuiltinSkeleton().forward(data)
    kp = np.concatenate([fk.hand_keypoints("left"), fk.hand_keypoints("right")], axis=1)
    x, y, z = kp[..., 0], kp[..., 1], kp[..., 2]
    # torso as a box whose front is at z = 0.10 m; touching it (contact signs) is allowed,
    # reaching 2 cm into it is not
    in_front_layer = (np.abs(x) < 0.15) & (y > -0.05) & (y < 0.45) & (z < 0.10)
    assert in_front_layer.mean() < 1e-3
    assert not (in_front_layer & (z < 0.08)).any()
    # signing space: while the hand is raised, the wrist is 15-50 cm in front of the pelvis plane
    for side in ("left", "right"):
        w = fk.joint(f"{side}_wrist")
        raised = w[:, 1] > 0.15
        assert raised.any()
        assert (w[raised, 2] >= 0.149).all() and (w[raised, 2] < 0.5).all()
    # elbows hang: above shoulder height only while the hand is raised above the face
    for side in ("left", "right"):
        high_elbow = fk.joint(f"{side}_elbow")[:, 1] > fk.joint(f"{side}_shoulder")[:, 1] + 0.05
        assert (fk.joint(f"{side}_wrist")[high_elbow, 1] > 0.62).all()


def test_dictionary_instances(small_corpus):
    d = small_corpus.dictionary(["apple", "happy", "you"])
    assert set(d) == {"apple", "happy", "you"}
    for word, clips in d.items():
        assert len(clips) == 2
        assert all(c.text == word for c in clips)
        assert clips[0].data.shape != clips[1].data.shape or not np.array_equal(
            clips[0].data, clips[1].data
        )
    # the emotion adjective carries its facial expression
    assert np.abs(d["happy"][0].data[:, layout.EXPRESSION]).max() > 0.5


def test_fingerspelled_names(small_corpus):
    seg_data = small_corpus.render_gloss(["my", "name", "fs-anna"])
    assert np.isfinite(seg_data).all()
    alphabet = small_corpus.alphabet
    a_pose = alphabet.poses["A"]
    # some frame of the rendering holds the letter A (plus the canonical signer's zero offset)
    d = np.abs(seg_data[:, layout.RIGHT_HAND] - a_pose).max(axis=1)
    assert d.min() < 1e-4
    with pytest.raises(UnknownWordError, match="fs-an1"):
        small_corpus.render_gloss(["fs-an1"])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_sentences": 5}, "n_sentences"),
        ({"val_fraction": 0.4, "test_fraction": 0.2}, "fractions"),
        ({"oov_word_fraction": 0.0}, "oov_word_fraction"),
        ({"instances_per_word": 0}, "instances"),
    ],
)
def test_bad_config_raises(kwargs, match):
    with pytest.raises(CorpusConfigError, match=match):
        SynthSign(**kwargs)


def test_bad_names_raise(small_corpus):
    with pytest.raises(UnknownSplitError, match="training"):
        small_corpus.split("training")
    with pytest.raises(UnknownWordError, match="zebra"):
        small_corpus.render_gloss(["zebra"])
    with pytest.raises(UnknownWordError):
        small_corpus.dictionary(["zebra"])


def test_npz_cache_round_trip(tmp_path):
    c = SynthSign.cached(tmp_path, seed=5, n_sentences=20, n_oov=2)
    files = list(tmp_path.glob("*.npz"))
    assert len(files) == 1
    again = SynthSign(seed=5, n_sentences=20, n_oov=2)
    assert again.load_cache(files[0])
    for s in SPLITS:
        assert [m.data.shape for m in again.split(s)] == [m.data.shape for m in c.split(s)]
        for a, b in zip(again.split(s), c.split(s), strict=True):
            np.testing.assert_array_equal(a.data, b.data)
            assert a.text == b.text
    assert not SynthSign(seed=6, n_sentences=20, n_oov=2).load_cache(files[0])


def test_fingerspelling_palm_faces_forward_fingers_up(small_corpus):
    data = small_corpus.render_gloss(["fs-abc"])
    fk = BuiltinSkeleton().forward(data)
    t = data.shape[0] // 2
    palm = fk.wrist_rotation("right")[t] @ np.array([0.0, -1.0, 0.0])
    fingers = fk.joint("right_middle1")[t] - fk.joint("right_wrist")[t]
    assert palm[2] > 0.8 and fingers[1] / np.linalg.norm(fingers) > 0.8


def test_shipped_inventory_matches_a_fresh_computation():
    from robostar_data.synth.corpus import distinct_inventory, sign_inventory

    words = lx.all_words()
    assert sign_inventory(words, seed=0, fps=24.0) == distinct_inventory(words, seed=0, fps=24.0)


def test_elbows_stay_beside_the_torso(small_corpus):
    data = np.concatenate([m.data for m in small_corpus.split("val")])
    fk = BuiltinSkeleton().forward(data)
    for side in ("left", "right"):
        e = fk.joint(f"{side}_elbow")
        inside = (np.abs(e[:, 0]) < 0.14) & (e[:, 2] < 0.09) & (e[:, 1] > 0) & (e[:, 1] < 0.45)
        assert inside.mean() < 0.01


def test_two_handed_signs_keep_hands_on_their_side(small_corpus):
    words = [
        w
        for w in small_corpus.lexicon
        if small_corpus.signs[w].hands in ("symmetric", "alternating")
    ]
    f = small_corpus.sign_features(words)  # (W, 16, 42, 3): left hand 0-20, right 21-41
    crossing = (f[:, :, :21, 0] < -0.01).any(axis=(1, 2)) | (f[:, :, 21:, 0] > 0.01).any(
        axis=(1, 2)
    )
    assert crossing.mean() < 0.05


def test_soft_limit_is_identity_inside_and_bounded_outside():
    from robostar_data.synth.render import soft_limit

    x = np.linspace(-5, 5, 1001)
    y = soft_limit(x, knee=1.2, limit=1.7)
    inside = np.abs(x) <= 1.2
    np.testing.assert_array_equal(y[inside], x[inside])
    assert np.abs(y).max() < 1.7 and (np.diff(y) > 0).all()


def test_template_anchor_words_are_never_held_out(small_corpus):
    from robostar_data.synth.corpus import _TEMPLATE_WORDS

    assert not set(small_corpus.oov_words) & _TEMPLATE_WORDS
    assert {"have", "go", "like"} <= _TEMPLATE_WORDS
