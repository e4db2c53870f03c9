"""
The laser scan model: which robots scan when, what they read, and their noise (ROS-free).

A group's robots scan together every ``scan_publish_dur`` of simulated time (``Scanner.due``):
the beams are cast on the map and on the other robots' bodies (``core.scan``), a beam that hits
nothing within ``scan_range_max`` reads inf (or ``scan_range_max + 1`` without
``scan_use_inf``), and Gaussian noise of ``scan_noise_std`` is drawn from one stream per robot,
seeded by ``noise_seed`` and the robot's name (the same seed, the same scans). The values come
from the parameter rows (``ScanModel.from_config``), so the offline bag and the simulator scan
alike.
"""

from dataclasses import dataclass
import zlib

from mobile_robot_kinematics.core import contacts, scan as cast
import numpy as np


@dataclass(frozen=True)
class ScanModel:
    """The scan parameters of one configuration (a group's, or the defaults')."""

    angle_min: float
    angle_max: float
    angle_increment: float
    range_min: float
    range_max: float
    period_ns: int
    use_inf: bool = True
    noise_std: float = 0.0

    @classmethod
    def from_config(cls, config):
        """Return the model of a SimulatorConfig's scan rows."""
        return cls(config.scan_angle_min, config.scan_angle_max, config.scan_angle_increment,
                   config.scan_range_min, config.scan_range_max,
                   int(round(config.scan_publish_dur * 1e9)), config.scan_use_inf,
                   config.scan_noise_std)

    @property
    def beams(self):
        """Return the beam angles relative to the sensor (LaserScan's convention)."""
        return cast.beam_angles(self.angle_min, self.angle_max, self.angle_increment)

    def finish(self, ranges, noise=None):
        """
        Return float32 ranges of cast ones (R, B): past range_max inf, noise, use_inf applied.

        ``noise``: one numpy Generator per row (or None for no noise), drawn in row order.
        """
        ranges[ranges > self.range_max] = np.inf
        if self.noise_std > 0.0 and noise is not None:
            for row, rng in enumerate(noise):
                finite = np.isfinite(ranges[row])
                ranges[row, finite] = np.maximum(
                    ranges[row, finite] + rng.normal(0.0, self.noise_std, finite.sum()), 0.0)
        if not self.use_inf:
            ranges[~np.isfinite(ranges)] = self.range_max + 1.0
        return ranges.astype(np.float32)


class Scanner:
    """The scans of one group's robots: when they are due, their noise streams, their ranges."""

    def __init__(self, config):
        """Take the scan rows of ``config`` (a group's SimulatorConfig)."""
        self.config = config
        self.model = ScanModel.from_config(config)
        self.beams = self.model.beams
        self.next_ns = None
        self._noise = {}  # entity name: its generator

    def due(self, t_ns):
        """Return True when the group's robots scan at t_ns (then the next scan is set)."""
        if self.next_ns is not None and t_ns < self.next_ns:
            return False
        self.next_ns = t_ns + self.model.period_ns
        return True

    def noise(self, name):
        """Return the noise stream of the robot called ``name`` (seeded by noise_seed, name)."""
        rng = self._noise.get(name)
        if rng is None:
            seed = [self.config.noise_seed, zlib.crc32(name.encode())]
            rng = self._noise[name] = np.random.default_rng(seed)
        return rng

    def ranges(self, grid, eta, names, bodies=None, own=None):
        """
        Return the (R, B) float32 ranges of robots at eta (R, 3) named ``names``, now.

        ``bodies``: (x, y, radius, polygons or None) of every robot in the world, of which rows
        ``own`` are these robots' own (their beams start inside them); None: walls only.
        """
        model = self.model
        ranges = cast.cast_grid(grid, eta[:, 0], eta[:, 1], (eta[:, 2], self.beams),
                                model.range_max)
        if bodies is not None and len(bodies[0]) > 1:
            x, y, radius, polygons = bodies
            cast.cast_bodies(eta[:, 0], eta[:, 1], eta[:, 2], self.beams, ranges,
                             model.range_max, x, y, radius, own, polygons)
        noise = [self.noise(name) for name in names] if model.noise_std > 0.0 else None
        return model.finish(ranges, noise)


def due_scans(grid, groups, t_ns):
    """
    Return [(group, (R, B) float32 ranges)] of the groups whose robots scan at t_ns on ``grid``.

    Each group's ``Scanner`` (made at its first scan, anew when its configuration changes) says
    when; every robot's beams see the walls and the other robots' bodies, not its own.
    """
    found, bodies, first = [], None, 0
    for group in groups:
        own = np.arange(first, first + len(group.entities))  # its rows among every robot's
        first += len(group.entities)
        cfg = group.config
        if not cfg.scan or not group.entities:
            continue
        if group.scanner is None or group.scanner.config is not cfg:
            group.scanner = Scanner(cfg)
        if not group.scanner.due(t_ns):
            continue
        if bodies is None:
            _, x, y, radius = contacts.bodies(groups)
            bodies = (x, y, radius, contacts.footprints(groups))
        found.append((group, group.scanner.ranges(
            grid, group.plant.eta, [e.name for e in group.entities], bodies, own)))
    return found
