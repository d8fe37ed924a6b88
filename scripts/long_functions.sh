#!/usr/bin/env bash
# Library functions longer than a limit (issue 20: none over 160 lines outside diagnose/).
#   scripts/long_functions.sh [--max N] [--list]
# Measures every function of libafm/src with Universal Ctags (`ctags --fields=+ne`: start
# and end line; a lambda counts in the function that holds it). Prints "lines file function"
# for each function over N lines (default 160), longest first. --list prints all over 100
# lines for information and exits 0. Exit 1 when a function outside diagnose/ is over N and
# not in the pending list below; 77 (skipped) when ctags is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
max=160 list=0
while [ $# -gt 0 ]; do
  case $1 in
    --max) max=$2; shift 2 ;;
    --list) list=1; max=100; shift ;;
    *) echo "usage: $0 [--max N] [--list]" >&2; exit 2 ;;
  esac
done
command -v ctags >/dev/null || { echo "ctags (Universal Ctags) not found: skipped" >&2; exit 77; }
# Known long functions not split yet (issue 20 stays open while this list is not empty;
# remove an entry when its function is split): file:function.
pending=(
  "libafm/src/dem/simulate.cpp:simulate"
  "libafm/src/adhesion/contact.cpp:find_contact_point_near"
)
long=$(ctags --fields=+ne -x --_xformat='%{line} %{end} %F %N' --kinds-c++=f -R \
         --languages=c++ libafm/src 2>/dev/null |
       awk -v max="$max" '$2 != "-" { n = $2 - $1 + 1; if (n > max) print n, $3, $4 }' |
       sort -rn)
[ -n "$long" ] && echo "$long"
[ $list -eq 1 ] && exit 0
bad=0
while read -r n file fn; do
  [ -z "$n" ] && continue
  case $file in libafm/src/diagnose/*) continue ;; esac
  skip=0
  for p in "${pending[@]}"; do [ "$p" = "$file:$fn" ] && skip=1; done
  if [ $skip -eq 1 ]; then echo "  (known, not split yet: $file $fn)"; continue; fi
  echo "TOO LONG: $file $fn, $n lines (limit $max)" >&2
  bad=1
done <<< "$long"
exit $bad
