#!/usr/bin/env python3
"""Writes the temporal caching shots (docs/temporal.md) beside this script:

  cube_in_box.rib   the book's "cube in a box" (§6.6): a diffuse cube slides across the floor
                    of a closed box, static camera and light, 100 frames
  moving_light.rib  the same box and a still cube, the light circling under the ceiling
  flythrough.rib    the camera moves through a static room (the Cornell box with a sphere)

Every frame is its own FrameBegin/FrameEnd block; Option "icache" "temporalaccuracy" turns
temporal caching on for the shot (0: a cache per frame).
Usage: python3 scenes/temporal/make_shots.py [--frames N] [--dir DIR]
  --frames N  write the first N frames only (the motion stays that of the 100-frame shot)
"""
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))

HEADER = """##RenderMan RIB
# {title}
# Written by scenes/temporal/make_shots.py. Render: build/bin/reyes scenes/temporal/{name}
version 3.04
Option "icache" "float accuracy" [0.3] "float smoothing" [1.5]
Option "icache" "float temporalaccuracy" [0.05] "int maxlifespan" [20]
Option "icache" "string temporalgradients" ["interpolated"]
Format 256 256 1
PixelSamples 3 3
PixelFilter "gaussian" 2 2
ShadingRate 1
Projection "perspective" "fov" [70]
"""

BOX = """  AttributeBegin
    Surface "indirectmatte" "Kd" [0.8] "samples" [256]
    Color [0.75 0.75 0.75]
    Polygon "P" [-1 -1 1  1 -1 1  1 -1 -1  -1 -1 -1]
    Polygon "P" [-1 1 -1  1 1 -1  1 1 1  -1 1 1]
    Polygon "P" [-1 -1 1  -1 1 1  1 1 1  1 -1 1]
    Polygon "P" [1 -1 -1  1 1 -1  -1 1 -1  -1 -1 -1]
    Color [0.63 0.06 0.05]
    Polygon "P" [-1 -1 -1  -1 1 -1  -1 1 1  -1 -1 1]
    Color [0.14 0.45 0.09]
    Polygon "P" [1 -1 1  1 1 1  1 1 -1  1 -1 -1]
  AttributeEnd
"""

CUBE = """  AttributeBegin
    Attribute "identifier" "name" ["cube"]
    Surface "indirectmatte" "Kd" [0.8] "samples" [256]
    Color [0.8 0.7 0.3]
    Translate {x:.5f} -0.7 {z:.5f}
    Rotate {angle:.4f} 0 1 0
    PointsPolygons [4 4 4 4 4 4] [0 1 2 3  4 7 6 5  0 4 5 1  1 5 6 2  2 6 7 3  3 7 4 0]
      "P" [-0.3 -0.3 -0.3  0.3 -0.3 -0.3  0.3 -0.3 0.3  -0.3 -0.3 0.3
           -0.3 0.3 -0.3  0.3 0.3 -0.3  0.3 0.3 0.3  -0.3 0.3 0.3]
  AttributeEnd
"""


def light(x, y, z):
    return ('  LightSource "pointlight" 1 "from" [{:.5f} {:.5f} {:.5f}] "intensity" [0.7]'
            ' "lightcolor" [1 0.95 0.85] "shadowname" ["raytrace"]\n'.format(x, y, z))


def frame(n, name, camera, world):
    return ('FrameBegin {n}\nDisplay "{base}.{n:04d}.exr" "openexr" "rgba"\n{camera}WorldBegin\n'
            '{world}WorldEnd\nFrameEnd\n').format(n=n, base=name, camera=camera, world=world)


def write(name, title, frames):
    path = os.path.join(HERE, name + ".rib")
    with open(path, "w") as f:
        f.write(HEADER.format(title=title, name=name + ".rib"))
        for text in frames:
            f.write(text)
    print(path)


def main():
    global HERE
    count, span = 100, 100
    if "--frames" in sys.argv:
        count = int(sys.argv[sys.argv.index("--frames") + 1])
    if "--dir" in sys.argv:
        HERE = sys.argv[sys.argv.index("--dir") + 1]
    still = "Rotate -22 1 0 0\nTranslate 0 -0.4 0.97\n"
    # The cube crosses the floor, left to right, turning a quarter.
    cube = []
    for n in range(1, count + 1):
        s = (n - 1) / (span - 1)
        world = light(0, 0.9, 0) + BOX + CUBE.format(x=-0.55 + 1.1 * s, z=0.25, angle=90 * s)
        cube.append(frame(n, "cube_in_box", still, world))
    write("cube_in_box", "Temporal caching: the book's cube in a box (a cube moving, camera and light still)", cube)
    # The light circles under the ceiling once.
    moving = []
    for n in range(1, count + 1):
        a = 2 * math.pi * (n - 1) / span
        world = light(0.6 * math.cos(a), 0.85, 0.6 * math.sin(a)) + BOX + CUBE.format(x=0, z=0.1, angle=20)
        moving.append(frame(n, "moving_light", still, world))
    write("moving_light", "Temporal caching: a light moving around a still cube in a box", moving)
    # The camera moves in and turns: the records stay, new ones where new surfaces come into view.
    fly = []
    for n in range(1, count + 1):
        s = (n - 1) / (span - 1)
        camera = "Rotate {:.4f} 0 1 0\nTranslate {:.5f} 0 {:.5f}\n".format(-25 + 50 * s, -0.4 + 0.8 * s, 0.95 - 0.5 * s)
        world = light(0, 0.9, 0) + BOX + CUBE.format(x=0, z=0.1, angle=20)
        fly.append(frame(n, "flythrough", camera, world))
    write("flythrough", "Temporal caching: a camera flying through a still box", fly)


if __name__ == "__main__":
    main()
