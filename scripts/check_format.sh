#!/usr/bin/env bash
# clang-format --dry-run -Werror over what changed: every C/C++ line added or changed since
# BASE (default: the commit in .ci/format-base, where this check began; older code is formatted
# when it is next touched). New files are checked whole. A CTest test runs it.
# usage: scripts/check_format.sh [BASE]
set -u
cd "$(dirname "$0")/.."
command -v clang-format > /dev/null || { echo "check_format: clang-format not installed" >&2; exit 2; }
base=${1:-$(cat .ci/format-base 2> /dev/null)}
if ! git rev-parse --verify -q "$base^{commit}" > /dev/null 2>&1; then
    echo "check_format: no commit '$base' in this clone; nothing to compare with" >&2
    exit 2
fi
bad=0
files=0
while IFS= read -r f; do
    case $f in *.h|*.cpp|*.c) ;; *) continue ;; esac
    [ -f "$f" ] || continue
    files=$((files + 1))
    # The new side's line ranges of each hunk: @@ -a,b +c,d @@ -> --lines=c:c+d-1.
    lines=()
    while read -r range; do
        start=${range%,*}
        count=1
        [ "$range" != "$start" ] && count=${range#*,}
        [ "$count" -gt 0 ] && lines+=("--lines=$start:$((start + count - 1))")
    done < <(git diff -U0 "$base" -- "$f" | sed -n 's/^@@ -[0-9,]* +\([0-9,]*\) @@.*/\1/p')
    [ ${#lines[@]} -gt 0 ] || continue
    if ! clang-format --dry-run -Werror "${lines[@]}" "$f" 2> /tmp/check_format.$$; then
        head -20 /tmp/check_format.$$
        bad=1
    fi
done < <(git diff --name-only --diff-filter=AM "$base"; git ls-files --others --exclude-standard)
rm -f /tmp/check_format.$$
[ $bad -eq 0 ] && echo "check_format: $files changed files since ${base:0:12}, their changed lines formatted"
exit $bad
