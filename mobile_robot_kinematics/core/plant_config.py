"""The rules of a plant (``core.plant.Plant``), frozen: its step, timeouts, limits and realism."""

from dataclasses import dataclass
from typing import Optional

from mobile_robot_kinematics.core.wheels import WheelConfiguration


@dataclass(frozen=True)
class PlantConfig:
    """The rules of the plant; see the simulator's parameters for their meaning and units."""

    dt: float = 0.1
    integration_method: str = 'euler'
    cmd_timeout: float = 0.5
    holonomic: bool = True
    max_linear_speed: float = 0.0
    max_angular_speed: float = 0.0
    max_catchup: float = 1.0
    max_wheel_speed: float = 0.0
    drive: Optional[WheelConfiguration] = None
    max_linear_accel: float = 0.0
    max_angular_accel: float = 0.0
    max_wheel_accel: float = 0.0
    odom_noise: tuple = (0.0, 0.0, 0.0)
    wheel_noise: float = 0.0
    noise_seed: int = 0

    @property
    def realistic(self):
        """Return True when an acceleration limit or odometry noise is on."""
        return bool(self.max_linear_accel or self.max_angular_accel or self.max_wheel_accel
                    or any(self.odom_noise) or self.wheel_noise)
