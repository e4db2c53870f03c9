"""
The worlds this package ships, drawn by code: ``python -m mobile_robot_kinematics.tools.worlds``.

Each is a map as map_saver writes one (a trinary PGM and its YAML), so that nav2_map_server
serves it unchanged: ``room`` (10 x 8 m: walls, a box, a pillar, a half wall) and
``warehouse`` (40 x 30 m: two blocks of racks with 2.2 m aisles around an open floor where
100 robots start on the default 1 m grid).
"""

import argparse
import os
import sys

from mobile_robot_kinematics.resources import write_map
import numpy as np

RESOLUTION = 0.05


class Canvas:
    """Draw the cells of a map in world coordinates (metres)."""

    def __init__(self, width_m, height_m, origin):
        """Make a free floor of width_m x height_m, its bottom-left corner at origin (x, y)."""
        self.origin = origin
        self.cells = np.zeros((round(height_m / RESOLUTION), round(width_m / RESOLUTION)),
                              np.int8)
        rows, cols = np.indices(self.cells.shape)
        self.x = origin[0] + (cols + 0.5) * RESOLUTION  # cell centres
        self.y = origin[1] + (rows + 0.5) * RESOLUTION

    def box(self, x0, y0, x1, y1):
        """Fill the cells whose centres lie in the box."""
        self.cells[(self.x >= x0) & (self.x <= x1) & (self.y >= y0) & (self.y <= y1)] = 100

    def disc(self, cx, cy, radius):
        """Fill the cells whose centres lie in the disc."""
        self.cells[(self.x - cx) ** 2 + (self.y - cy) ** 2 <= radius ** 2] = 100

    def border(self, thickness=0.1):
        """Wall the map in."""
        x0, y0 = self.origin
        x1 = x0 + self.cells.shape[1] * RESOLUTION
        y1 = y0 + self.cells.shape[0] * RESOLUTION
        for box in ((x0, y0, x1, y0 + thickness), (x0, y1 - thickness, x1, y1),
                    (x0, y0, x0 + thickness, y1), (x1 - thickness, y0, x1, y1)):
            self.box(*box)

    def save(self, folder, name):
        """Write name.yaml and name.pgm into folder."""
        write_map(os.path.join(folder, name + '.yaml'), self.cells, RESOLUTION,
                  (self.origin[0], self.origin[1], 0.0))


def room():
    """Return the room: 10 x 8 m around the origin, a box, a pillar and a half wall."""
    canvas = Canvas(10.0, 8.0, (-5.0, -4.0))
    canvas.border()
    canvas.box(2.0, 1.0, 3.0, 2.0)
    canvas.disc(-2.5, 1.5, 0.5)
    canvas.box(-1.0, -4.0, -0.9, -1.5)
    return canvas


def warehouse():
    """Return the warehouse: racks 0.8 m deep, 2.2 m aisles, open floor over (-2..11)^2."""
    canvas = Canvas(40.0, 30.0, (-15.0, -10.0))
    canvas.border()
    for y in np.arange(-8.0, 18.5, 3.0):
        canvas.box(-13.0, y, -4.0, y + 0.8)
        canvas.box(13.0, y, 23.0, y + 0.8)
    for x in (1.0, 5.0, 9.0):  # columns of the hall, between the start rows
        canvas.disc(x - 0.5, 14.5, 0.3)
    return canvas


WORLDS = {'room': room, 'warehouse': warehouse}


def main(argv=None):
    """Write every world into the folder given (default: the repository's worlds/)."""
    parser = argparse.ArgumentParser(prog='worlds', description=__doc__.splitlines()[1])
    here = os.path.join(os.path.dirname(__file__), '..', '..', 'worlds')
    parser.add_argument('folder', nargs='?', default=os.path.normpath(here))
    args = parser.parse_args(argv)
    if not os.path.isdir(args.folder):
        print(f'worlds: {args.folder} is not a folder', file=sys.stderr)
        return 2
    for name, make in WORLDS.items():
        make().save(args.folder, name)
        print(os.path.join(args.folder, name + '.yaml'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
