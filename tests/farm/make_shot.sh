#!/usr/bin/env bash
# Writes a small shot of N frames (default 12) to stdout: the book's cube in a box at 48x48,
# the cube moving, temporal caching on (TEMPORAL=0: off). Frames write shot.NNNN.exr.
# SHARED=1: no temporal caching, the cube still and the camera panning, every frame reading
# and writing one cache file (Option "icache" "file" ["shared.icache"] "mode" ["rw"]).
n=${1:-12}
echo '##RenderMan RIB'
echo 'version 3.04'
if [ "${SHARED:-0}" = 1 ]; then
  echo 'Option "icache" "float accuracy" [0.4] "string file" ["shared.icache"] "string mode" ["rw"]'
elif [ "${TEMPORAL:-1}" = 1 ]; then
  echo 'Option "icache" "float accuracy" [0.4] "float temporalaccuracy" [0.05] "int maxlifespan" [20]'
else
  echo 'Option "icache" "float accuracy" [0.4]'
fi
echo 'Format 48 48 1'
echo 'PixelSamples 2 2'
echo 'Projection "perspective" "fov" [70]'
for ((f = 1; f <= n; ++f)); do
  x=$(awk -v f="$f" 'BEGIN { printf "%.4f", -0.5 + 0.08 * f }')
  pan=0
  if [ "${SHARED:-0}" = 1 ]; then pan=$(awk -v f="$f" 'BEGIN { printf "%.3f", 2 * f - 12 }'); x=-0.3; fi
  printf 'FrameBegin %d\n' "$f"
  printf 'Display "shot.%04d.exr" "openexr" "rgba"\n' "$f"
  [ -n "${MISSING_AT:-}" ] && [ "$f" = "$MISSING_AT" ] && echo 'ReadArchive "no-such-archive.rib"'
  cat <<RIB
Rotate -22 1 0 0
Rotate $pan 0 1 0
Translate 0 -0.4 0.97
WorldBegin
  LightSource "pointlight" 1 "from" [0 0.9 0] "intensity" [0.7] "shadowname" ["raytrace"]
  AttributeBegin
    Surface "indirectmatte" "Kd" [0.8] "samples" [64]
    Color [0.75 0.75 0.75]
    Polygon "P" [-1 -1 1  1 -1 1  1 -1 -1  -1 -1 -1]
    Polygon "P" [-1 1 -1  1 1 -1  1 1 1  -1 1 1]
    Polygon "P" [-1 -1 1  -1 1 1  1 1 1  1 -1 1]
    Color [0.63 0.06 0.05]
    Polygon "P" [-1 -1 -1  -1 1 -1  -1 1 1  -1 -1 1]
    Color [0.14 0.45 0.09]
    Polygon "P" [1 -1 1  1 1 1  1 1 -1  1 -1 -1]
  AttributeEnd
  AttributeBegin
    Attribute "identifier" "name" ["cube"]
    Surface "indirectmatte" "Kd" [0.8] "samples" [64]
    Color [0.8 0.7 0.3]
    Translate $x -0.7 0.25
    PointsPolygons [4 4 4 4 4 4] [0 1 2 3  4 7 6 5  0 4 5 1  1 5 6 2  2 6 7 3  3 7 4 0]
      "P" [-0.3 -0.3 -0.3  0.3 -0.3 -0.3  0.3 -0.3 0.3  -0.3 -0.3 0.3
           -0.3 0.3 -0.3  0.3 0.3 -0.3  0.3 0.3 0.3  -0.3 0.3 0.3]
  AttributeEnd
WorldEnd
FrameEnd
RIB
done
