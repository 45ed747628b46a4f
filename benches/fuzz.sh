#!/usr/bin/env bash
# The long run of the input fuzzing that `scripts/test` runs a bounded share of: every
# mutation of every number of every file in scenarios/ through the scenario loader and,
# one by one, through `mmr plan` (exit 0, 1 or 2 within 10 s each, never a panic); every
# number of a run.json mutated through the render input; hypothesis over the Python API
# with many more examples. Budget per Rust part: MMR_FUZZ_BUDGET_S (default here 900 s);
# hypothesis examples per property: MMR_FUZZ_EXAMPLES (default here 2000). Needs .venv
# (scripts/python-env) with the mmr wheel installed (as scripts/test leaves it).
set -euo pipefail
cd "$(dirname "$0")/.."
export MMR_FUZZ_BUDGET_S="${MMR_FUZZ_BUDGET_S:-900}"
export MMR_FUZZ_STRIDE="${MMR_FUZZ_STRIDE:-1}"
export MMR_FUZZ_EXAMPLES="${MMR_FUZZ_EXAMPLES:-2000}"
export PYO3_PYTHON="$PWD/.venv/bin/python"
cargo test --release --locked -p mmr-cli --test input_fuzz -- --nocapture --test-threads 1 2>&1 | grep -v '^exit 1:' || exit 1
"$PYO3_PYTHON" -m pytest -q crates/mmr-py/tests/test_fuzz.py
