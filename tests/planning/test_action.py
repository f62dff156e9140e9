"""Dig actions: the start pose by inverse kinematics against the linkage's
own forward kinematics, the declared dig as an action, bad settings."""
import math

import numpy as np
import pytest

import hydrasim
from hydrasim.planning import DigAction, Unreachable, apply, declared_action, start_pose
from tests.conftest import ROOT

AUTODIG = ROOT / "circuits" / "excavator_20t_autodig.yaml"


@pytest.fixture(scope="module")
def circuit():
    return hydrasim.load_circuit(AUTODIG)


@pytest.mark.parametrize("x, z, bucket_deg", [(8.8, 0.9, -80.0), (7.2, 0.3, -95.0),
                                              (9.4, 0.3, -60.0), (6.0, -0.5, -110.0)])
def test_start_pose_puts_the_tip_where_asked(circuit, x, z, bucket_deg):
    linkage = circuit.component("att").linkage
    q = start_pose(linkage, x, z, math.radians(bucket_deg))
    (tx, tz), _ = linkage.tip(q)               # the linkage's forward kinematics
    assert (tx, tz) == pytest.approx((x, z), abs=1e-9)
    assert q.sum() == pytest.approx(math.radians(bucket_deg), abs=1e-12)
    assert q[1] < 0                             # arm folded under the boom


def test_out_of_reach_and_joint_limits_are_named(circuit):
    linkage = circuit.component("att").linkage
    with pytest.raises(Unreachable, match="reach"):
        start_pose(linkage, 14.0, 0.3, math.radians(-80))
    with pytest.raises(Unreachable, match="bucket angle"):
        start_pose(linkage, 8.0, 0.3, math.radians(-15))


def test_declared_action_reproduces_the_circuit(circuit):
    naive = declared_action(circuit)
    assert naive.depth == pytest.approx(1.0)            # dig_z -1 m below level ground
    assert naive.force_ref == pytest.approx(150e3)
    c = apply(circuit, naive)
    for key in ("boom_angle_init", "arm_angle_init", "bucket_angle_init"):
        assert c.component("att")[key] == pytest.approx(circuit.component("att")[key], abs=1e-9)
    assert c.component("autodig")["dig_z"] == pytest.approx(-1.0)
    # the circuit itself is left as it was
    assert apply(circuit, DigAction(8.0, math.radians(-90), 0.5, 200e3)) is not circuit
    assert circuit.component("autodig")["dig_z"] == pytest.approx(-1.0)
    assert circuit.component("autodig")["force_ref"] == pytest.approx(150e3)


def test_unknown_controller_setting_is_explained(circuit):
    action = DigAction(8.0, math.radians(-90), 0.5, 200e3, settings=(("arm_endd", 1.0),))
    with pytest.raises(hydrasim.HydrasimError, match="did you mean 'arm_end'"):
        apply(circuit, action)


def test_settings_reach_the_controller(circuit):
    c = apply(circuit, DigAction(8.0, math.radians(-90), 0.5, 200e3,
                                 settings=(("arm_end", 1.1), ("force_span", 80e3))))
    ad = c.component("autodig")
    assert (ad["arm_end"], ad["force_span"], ad["force_ref"]) == (1.1, 80e3, 200e3)
    assert np.isclose(ad["dig_z"], -0.5)
