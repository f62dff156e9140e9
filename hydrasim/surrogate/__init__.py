"""Learned actuator models (issue 9): small recurrent networks fitted from
logs, beside the physical model."""
from hydrasim.surrogate.data import JOINTS, actuator_sequence  # noqa: F401
from hydrasim.surrogate.net import ActuatorNet, Sequence, fit  # noqa: F401
