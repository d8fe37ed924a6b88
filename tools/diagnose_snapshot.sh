#!/bin/sh
# Snapshot of `afm diagnose FILE --json` over every CSV of the given folders, one line per
# file, with the wall-clock key (wall_s) removed: two builds whose snapshots are equal give
# the same diagnosis. Used to show that a refactor keeps every output the same:
#   tools/diagnose_snapshot.sh OLD_AFM DIR... > before.txt
#   tools/diagnose_snapshot.sh NEW_AFM DIR... > after.txt; diff before.txt after.txt
# afm links libafm.so through its build tree's RUNPATH: copy each build's libafm.so* beside
# its afm and run with LD_LIBRARY_PATH=that folder, or both runs use the same library.
set -eu
afm="$1"; shift
for dir in "$@"; do
  for f in "$dir"/*.csv; do
    printf '%s ' "$(basename "$f")"
    "$afm" diagnose "$f" --json 2>&1 | sed -E 's/"wall_s": *[-0-9.eE+]+,? *//g' | tr -d '\n'
    echo
  done
done
