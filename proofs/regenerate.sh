#!/usr/bin/env bash
# Regenerate every certificate (and counterexample) in proofs/ (run from the repository root after `pip install -e .`).
# Each command is also listed in proofs/README.md next to the claim it proves.
set -euo pipefail
cd "$(dirname "$0")/.."
lmicons certify paper-example-1 --h 0.4056 --save proofs/paper-example-1-h0.4056.json
lmicons max-h   paper-example-1 --quiet    --save proofs/paper-example-1-max-h.json
lmicons rate    paper-example-1 --h 0.4056 --quiet --save proofs/paper-example-1-rate-h0.4056.json
lmicons certify paper-example-2 --h 0.01   --save proofs/paper-example-2-h0.01.json
lmicons max-h   paper-example-2 --quiet    --save proofs/paper-example-2-max-h.json
lmicons rate    paper-example-2 --h 0.01   --quiet --save proofs/paper-example-2-rate-h0.01.json
lmicons rate    path-3          --h 0.6    --quiet --save proofs/path-3-rate-h0.6.json
lmicons max-h   directed-switching-pair --quiet --degree 2 --save proofs/directed-switching-pair-max-h.json
lmicons max-h   directed-switching-pair --quiet --method sos --degree 6 \
                --save proofs/directed-switching-pair-max-h-sos.json
lmicons max-h   directed-switching-pair --quiet --method path-complete --order 3 \
                --save proofs/directed-switching-pair-max-h-pathcomplete.json
lmicons max-h   directed-switching-pair --quiet --save proofs/directed-switching-pair-max-h-polytope.json \
                --save-counterexample proofs/directed-switching-pair-cycle16-counterexample.json
lmicons falsify directed-switching-pair --h 806117282263/1000000000000 --modes DT \
                --save proofs/directed-switching-pair-counterexample.json || test $? -eq 1   # exit 1: DISPROVED
lmicons max-h   chain-and-ring-6 --quiet --save proofs/chain-and-ring-6-max-h-stochastic.json
lmicons max-h   complex-mode-4 --quiet --save proofs/complex-mode-4-max-h-complex-polytope.json \
                --save-counterexample proofs/complex-mode-4-counterexample.json
lmicons max-h   paper-example-2 --sector 0.5,1 --quiet --save proofs/paper-example-2-sector-max-h.json
lmicons max-h   directed-switching-pair --dwell 3,dt --quiet --save proofs/directed-switching-pair-dwell3-max-h.json
# the dwell search's own certificate (max-h --dwell 2,0.1 answers with the arbitrary-switching
# polytope, which proves more)
python -c "import lmicons; from lmicons.search.dwell import max_h_dwell; \
max_h_dwell(lmicons.GraphSet.example('directed-switching-pair'), lmicons.Dwell(2, '1/10'), \
falsify=False).certificate.save('proofs/directed-switching-pair-dwell2-tau0.1-max-h.json')"
lmicons max-h   directed-switching-pair --dwell 2,dt --quiet \
                --save-counterexample proofs/directed-switching-pair-dwell2-counterexample.json
lmicons max-delay paper-example-2 --quiet --save proofs/paper-example-2-max-delay.json \
                --save-counterexample proofs/paper-example-2-max-delay-counterexample.json
for f in proofs/*.json; do lmicons check "$f" > /dev/null && echo "valid: $f"; done
