#!/bin/bash
# How docs/ablations/study/tokenizer_vq.pt was made: the embedded default's tokenizer recipe
# (docs/model_card.md, steps 1 and 6) with --quantizer vq (100 epochs, 65 min; then the
# decoder-only hold-gate fine-tune with the codebook frozen, 20 epochs, 11 min).
set -e
cd "$(dirname "$0")/../../.."
nice -n 19 .venv/bin/python scripts/train_tokenizer.py --out outputs/ablate31/tok_vq --quantizer vq \
    --width 128 --latent-dim 128 --depth 3 --causal-decoder --epochs 100 --lr 5e-4 \
    --lr-schedule cosine --warmup-updates 200 --threads 1 --eval-every-epochs 5
nice -n 19 .venv/bin/python scripts/train_tokenizer.py --out outputs/ablate31/tok_vq_gate \
    --init-from outputs/ablate31/tok_vq/best.pt --decoder-only --hold-gate \
    --velocity-weight 1 --velocity-loss l1 --epochs 20 --lr 2e-4 --lr-schedule cosine \
    --warmup-updates 50 --threads 1 --eval-every-epochs 5
.venv/bin/python -c "from robostar_generator.tokenizer import MotionTokenizer as T; \
    T.load('outputs/ablate31/tok_vq_gate/last.pt').save('docs/ablations/study/tokenizer_vq.pt')"
