#!/usr/bin/env bash
# The module layering of DEVELOPERS.md, checked on the sources: util includes nothing of the
# project; the leaves (ribparse, shading, raytrace, icache) include only util and themselves;
# preview adds icache (it splats icache's records); reyes sits on all of those; apps on reyes.
# Prints each include that breaks a rule and exits 1 when there is one. A CTest test runs it.
set -u
cd "$(dirname "$0")/.."

allowed() {  # module -> the modules its files may include besides itself
    case $1 in
        util) echo "" ;;
        ribparse|shading|raytrace|icache) echo "util" ;;
        preview) echo "util icache" ;;
        reyes) echo "util ribparse shading raytrace icache preview" ;;
        apps) echo "util ribparse shading raytrace icache preview reyes apps" ;;
    esac
}
modules="util ribparse shading raytrace icache preview reyes apps"
bad=0
checked=0
for m in $modules; do
    ok=" $m $(allowed "$m") "
    while IFS= read -r -d '' f; do
        checked=$((checked + 1))
        # #include "X/..." where X is one of the modules.
        while IFS=: read -r line inc; do
            target=${inc#*\"}
            target=${target%%/*}
            case " $modules " in *" $target "*) ;; *) continue ;; esac
            case "$ok" in *" $target "*) ;; *)
                echo "$f:$line: $m may not include $target ($inc)"
                bad=1 ;;
            esac
        done < <(grep -n '^[[:space:]]*#[[:space:]]*include[[:space:]]*"' "$f" | sed 's/:[[:space:]]*#[[:space:]]*include[[:space:]]*/:/')
    done < <(find "$m" -type f \( -name '*.h' -o -name '*.cpp' -o -name '*.c' \) -print0)
done
if [ $checked -eq 0 ]; then
    echo "check_layers: no sources found" >&2
    exit 2
fi
[ $bad -eq 0 ] && echo "check_layers: $checked files, every include within its layer"
exit $bad
