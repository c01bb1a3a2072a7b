#!/usr/bin/env bash
# Fails when tests/snapshots/ holds a snapshot no test used: run the test suite with
# INSTA_SNAPSHOT_REFERENCES_FILE=FILE (insta appends every snapshot file it reads or writes to
# FILE), then `bash scripts/unreferenced-snapshots.sh FILE`. What `cargo insta test
# --unreferenced=reject` does, without needing cargo-insta.
set -euo pipefail
cd "$(dirname "$0")/.."
refs=${1:?usage: unreferenced-snapshots.sh REFERENCES_FILE}
if [ ! -s "$refs" ]; then
  echo "unreferenced-snapshots: $refs is empty; was the suite run with INSTA_SNAPSHOT_REFERENCES_FILE set?" >&2
  exit 1
fi
used=$(while read -r p; do basename "$p"; done <"$refs" | sort -u)
stale=$(for f in tests/snapshots/*.snap; do basename "$f"; done | sort | comm -23 - <(printf '%s\n' "$used"))
if [ -n "$stale" ]; then
  echo "snapshots no test references (delete them, or restore the test):" >&2
  printf '  tests/snapshots/%s\n' $stale >&2
  exit 1
fi
echo "unreferenced-snapshots: every file in tests/snapshots/ is used"
