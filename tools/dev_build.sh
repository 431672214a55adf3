#!/usr/bin/env bash
# Rebuild the native extension in place for development, without pip:
# builds the release library and swaps it into python/totter atomically,
# so running processes keep the old copy. (`pip install -e .` does the same
# through maturin, more slowly.)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --features python --manifest-path engine/Cargo.toml
cp engine/target/release/libtotter_engine.so python/totter/._engine.tmp
mv python/totter/._engine.tmp python/totter/_engine.abi3.so
