#!/usr/bin/env bash
# Nightly fuzzing of the live stream's message decoder for a bounded time (default 60 s).
# Needs a nightly toolchain and cargo-fuzz: rustup toolchain install nightly; cargo install cargo-fuzz
set -euo pipefail
cd "$(dirname "$0")"
cargo +nightly fuzz run live_message -- -max_total_time="${1:-60}"
