#!/usr/bin/env bash
# The big failure-rate campaign on random worlds (README, "Random worlds"): 500 worlds of
# the default class, each run in both NMPC modes, every run re-checked on the real shapes
# and classified; writes out/campaign/campaign.json and campaign.md and prints the table.
# About 1 s of wall time per run on a 2-core machine, two at once: some 15 minutes.
# Extra arguments are passed on, e.g. `benches/campaign.sh --keep-runs` or
# `--class my-class.yaml`.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked -p mmr-cli
exec target/release/mmr campaign --seeds 100000..100500 --mode both --out out/campaign "$@"
