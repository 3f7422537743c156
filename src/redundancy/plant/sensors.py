"""Joint and pressure sensors of sec. 5.1, read through the analog input's ADC.

* Encoders on ``theta1`` and ``theta2``: 7200 steps per revolution, 0.05 deg (eq. 5.1).
* Stroke potentiometer on ``delta``: ``displacement = 0.0739 m/V * voltage`` (eq. 5.2).
* Pressure sensors: 0..400 bar = 0..10 V.

The analog channels go through the NI 9201 of sec. 5.4: 12 bits over +-10 V, one LSB = 4.88
mV, i.e. 0.36 mm of stroke and 0.195 bar of pressure. Quantisation rounds to the nearest step;
the sensors are noise-free, so a run is deterministic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .. import _validation as v
from . import _ops as ops

__all__ = ["Sensors"]


@dataclass(frozen=True)
class Sensors:
    """Resolution and scaling of the arm's sensors.

    Attributes:
        encoder_steps: Encoder steps per revolution.
        potentiometer_gain: Stroke potentiometer scale [m/V].
        pressure_range: Pressure at full sensor output [Pa] (400 bar).
        pressure_voltage: Sensor output at ``pressure_range`` [V].
        adc_bits: ADC resolution [bits].
        adc_range: ADC input range +-[V].
    """

    encoder_steps: int = 7200
    potentiometer_gain: float = 0.0739
    pressure_range: float = 400e5
    pressure_voltage: float = 10.0
    adc_bits: int = 12
    adc_range: float = 10.0

    def validate(self) -> None:
        """Raise InvalidInputError for a non-physical value."""
        v.as_scalar("encoder_steps", self.encoder_steps, positive=True)
        v.as_scalar("potentiometer_gain", self.potentiometer_gain, positive=True)
        v.as_scalar("pressure_range", self.pressure_range, positive=True)
        v.as_scalar("adc_bits", self.adc_bits, low=1, high=32)
        v.as_scalar("adc_range", self.adc_range, positive=True)

    @property
    def encoder_resolution(self) -> float:
        """One encoder step [rad]."""
        return 2.0 * math.pi / self.encoder_steps

    @property
    def adc_lsb(self) -> float:
        """One ADC step [V]."""
        return 2.0 * self.adc_range / 2**self.adc_bits

    def _adc(self, voltage):
        lsb = self.adc_lsb
        top = self.adc_range - lsb
        return ops.clip(lsb * ops.floor(voltage / lsb + 0.5), -self.adc_range, top)

    def encoder(self, angle):
        """Measured angle [rad]: rounded to the nearest encoder step."""
        res = self.encoder_resolution
        return res * ops.floor(angle / res + 0.5)

    def potentiometer(self, displacement):
        """Measured displacement [m] through the potentiometer and the ADC."""
        return self.potentiometer_gain * self._adc(displacement / self.potentiometer_gain)

    def pressure(self, pressure):
        """Measured pressure [Pa] through the 0..10 V sensor and the ADC."""
        scale = self.pressure_voltage / self.pressure_range
        volts = ops.clip(pressure * scale, 0.0, self.pressure_voltage)
        return self._adc(volts) / scale

    def joints(self, q):
        """Measured ``(theta1, theta2, delta)`` as a list of three values."""
        return [self.encoder(q[0]), self.encoder(q[1]), self.potentiometer(q[2])]
