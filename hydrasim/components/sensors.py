"""Sensors: read a node quantity into a signal (ideal, no lag)."""
from __future__ import annotations

from numba import njit

from hydrasim.components.base import (HYDRAULIC, ROTATIONAL, SIGNAL_OUT, TRANSLATIONAL,
                                      Component, Param, Port, register)


@njit(cache=True, inline="always")
def sensor_kernel(t, y, yp, res, w, P, I):
    w[I[1]] = P[0] * w[I[0] + int(P[2])] + P[1]


class Sensor(Component):
    """The sensors' base: ``out = gain * quantity + offset`` of the node at
    ``port`` (``slot``: which of the node's quantities)."""
    kernel = sensor_kernel
    acts_on_ports = False
    slot = 0
    params = (Param("gain", "1", 1.0, "sensor gain"), Param("offset", "any", 0.0, "offset"))

    def pack(self, fluid):
        return [self["gain"], self["offset"], float(self.slot)]


def _doc(what, unit, kind):
    return (f"{what} sensor: ``out = gain * {unit.split()[0]} + offset``.\n\n"
            f"    Ports: ``port`` ({kind}), ``out`` (signal out, {unit.split()[1]}).\n"
            f"    Parameters: ``gain`` (1), ``offset`` (0, SI).\n")


@register
class PressureSensor(Sensor):
    __doc__ = _doc("Pressure", "p [Pa]", "hydraulic")
    type_name = "pressure_sensor"
    ports = (Port("port", HYDRAULIC), Port("out", SIGNAL_OUT, "pressure [Pa]"))
    slot = 0


@register
class PositionSensor(Sensor):
    __doc__ = _doc("Position", "x [m]", "translational")
    type_name = "position_sensor"
    ports = (Port("port", TRANSLATIONAL), Port("out", SIGNAL_OUT, "position [m]"))
    slot = 0


@register
class VelocitySensor(Sensor):
    __doc__ = _doc("Velocity", "v [m/s]", "translational")
    type_name = "velocity_sensor"
    ports = (Port("port", TRANSLATIONAL), Port("out", SIGNAL_OUT, "velocity [m/s]"))
    slot = 1


@register
class AngleSensor(Sensor):
    __doc__ = _doc("Angle", "angle [rad]", "rotational")
    type_name = "angle_sensor"
    ports = (Port("port", ROTATIONAL), Port("out", SIGNAL_OUT, "angle [rad]"))
    slot = 0


@register
class SpeedSensor(Sensor):
    __doc__ = _doc("Speed", "omega [rad/s]", "rotational")
    type_name = "speed_sensor"
    ports = (Port("port", ROTATIONAL), Port("out", SIGNAL_OUT, "speed [rad/s]"))
    slot = 1
