"""The residual signature's dead-stop count (hydrasim/diagnose/signature.py)
on oscillators solved here: a mass on a spring with Coulomb friction stops
dead, one with a viscous loss rings on."""
import math

import numpy as np

from hydrasim.diagnose.signature import dead_stops, is_position

T = np.arange(0.0, 8.0, 0.01)          # 100 Hz, as the field logs
W = 2 * math.pi * 2.3                   # the boom's 2.3 Hz


def coulomb_ringdown(x0=3.7e-3, friction=0.3e-3, t0=1.0):
    """x'' + w^2 x = -w^2 f sign(x') from rest at x0 after t0 (half-swings
    shrink by 2 f, sticking once |x| <= f), integrated at 0.1 ms."""
    dt, x, v, out, t = 1e-4, x0, 0.0, [], 0.0
    stuck = False
    for tk in T:
        while t < tk:
            if t >= t0 and not stuck:
                a = -W * W * x - W * W * friction * (math.copysign(1.0, v) if v else
                                                      math.copysign(1.0, -x))
                v += a * dt
                x += v * dt
                if abs(v) < 1e-6 * W * x0 and abs(x) <= friction:
                    stuck, v = True, 0.0
            t += dt
        out.append(x)
    return np.array(out)


def test_a_coulomb_ringdown_stops_dead_and_a_viscous_one_does_not():
    x = coulomb_ringdown()
    assert dead_stops(T, x) == 1
    zeta = 0.05                                          # 0.6 % of x0 left at the end
    xv = np.where(T < 1.0, 3.7e-3, 3.7e-3 * np.exp(-zeta * W * (T - 1.0)) *
                  np.cos(W * math.sqrt(1 - zeta ** 2) * (T - 1.0)))
    assert dead_stops(T, xv) == 0


def test_moves_and_holds_are_counted_once_each():
    # ramp 0.2 m, hold 1 s, ramp back, hold to the end: two stops, not the still start
    x = np.interp(T, [0, 1, 2, 3, 4, 8], [0, 0, 0.2, 0.2, 0.0, 0.0])
    assert dead_stops(T, x) == 2
    assert dead_stops(T, np.full_like(T, 0.1)) == 0             # never moved
    assert dead_stops(T, np.sin(T)) == 0                        # never still
    assert is_position("boom_cyl.length") and is_position("arm.angle")
    assert not is_position("boom_cyl.p_cap")
