#!/bin/sh
# A RunProgram procedural (RISpec 3.2 pipe protocol): for each request "detail count radius"
# on standard input, writes a spiral of `count` coloured spheres of the given radius as RIB,
# then the '\377' byte that ends the reply. Fewer spheres when the spiral is small on screen.
while read -r detail count radius; do
    awk -v detail="$detail" -v n="$count" -v r="$radius" 'BEGIN {
        if (detail < 2000 && n > 8) n = 8   # level of detail: far away, fewer spheres
        for (i = 0; i < n; ++i) {
            a = i * 0.6; h = i / n
            printf "AttributeBegin\nColor %g %g %g\nTranslate %g %g %g\nSphere %g %g %g 360\nAttributeEnd\n",
                0.5 + 0.5 * cos(6.283 * h), 0.5 + 0.5 * cos(6.283 * (h + 0.33)), 0.5 + 0.5 * cos(6.283 * (h + 0.67)),
                1.2 * cos(a), 2 * h - 1, 1.2 * sin(a), r, -r, r
        }
    }'
    printf '\377'
done
