#!/bin/bash
# Continue (or reproduce) the ablation study of docs/ablations/report.md: rerunning skips every
# (variant, seed) already in results.jsonl and resumes the one being trained (when its
# last.pt is still here). Low priority and one thread, so the machine stays usable.
#   docs/ablations/study/run.sh            # seed 0: every row; then seed 1: ours, single_scale
set -e
cd "$(dirname "$0")/../../.."
common=(--out docs/ablations/study --report docs/ablations --threads 1
        --tokenizer fsq=default --tokenizer vq=docs/ablations/study/tokenizer_vq.pt
        --augment-seeds 1 2 3 4 5 6 --updates 3000 --n-test 60
        --history docs/ablations/history.md --notes docs/ablations/notes.md)
nice -n 19 .venv/bin/python scripts/ablate.py "${common[@]}" --seeds 0 \
    --variants ours single_scale neither sc_only gcc_only no_retrieval vq soke progressive
nice -n 19 .venv/bin/python scripts/ablate.py "${common[@]}" --seeds 1 --variants ours single_scale
