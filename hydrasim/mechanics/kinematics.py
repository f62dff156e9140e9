"""Compiled kinematics and dynamics of the boom / arm / bucket linkage.

Geometry vector ``G`` (all SI, link-frame coordinates), see ``pack_geometry``:

    0  B0x, B0z              boom foot (machine frame)
    2  Cb_x, Cb_z            boom cylinder base (machine frame)
    4  l1                    boom length B0 -> B1
    5  rb_x, rb_z            boom cylinder rod pin (boom frame)
    7  ab_x, ab_z            arm cylinder base (boom frame)
    9  l2                    arm length B1 -> B2
    10 ra_x, ra_z            arm cylinder rod pin (arm frame)
    12 kb_x, kb_z            bucket cylinder base (arm frame)
    14 P_x, P_z              rocker pivot (arm frame)
    16 a, b                  rocker and link lengths
    18 branch               +1 / -1: side of the rocker/link joint
    19 tip_x, tip_z         tooth tip (bucket frame)
    21 K_x, K_z             bucket link pin (bucket frame)
    23 m1, c1x, c1z, I1     boom mass, CoM (boom frame), inertia about CoM
    27 m2, c2x, c2z, I2     arm
    31 m3, c3x, c3z, I3     bucket
    35 Lr1, Lr2, Lr3         retracted pin-to-pin cylinder lengths
    38 g                     gravity [m/s^2]

Cylinder lengths depend on one joint each: ``L1(q1)``, ``L2(q2)``, ``L3(q3)``
(the bucket cylinder through the four-bar), so the cylinder Jacobian
``dL/dq`` is diagonal.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

NG = 39


@njit(cache=True)
def _rot(phi, x, z):
    return _rot_cs(math.cos(phi), math.sin(phi), x, z)


@njit(cache=True)
def _rot_cs(c, s, x, z):
    """(x, z) turned by the angle whose cosine and sine are c, s."""
    return c * x - s * z, s * x + c * z


@njit(cache=True)
def _dist_and_rate(dx, dz, ddx, ddz):
    """|d| and d|d|/dq for a vector d(q) with derivative dd."""
    L = math.sqrt(dx * dx + dz * dz)
    return L, (dx * ddx + dz * ddz) / L


@njit(cache=True)
def boom_cylinder(G, q1):
    """(L1, dL1/dq1): pin-to-pin length of the boom cylinder."""
    rx, rz = _rot(q1, G[5], G[6])
    dx = G[0] + rx - G[2]
    dz = G[1] + rz - G[3]
    return _dist_and_rate(dx, dz, -rz, rx)


@njit(cache=True)
def arm_cylinder(G, q2):
    """(L2, dL2/dq2): in the boom frame, base fixed, rod pin on the arm."""
    rx, rz = _rot(q2, G[10], G[11])
    dx = G[4] + rx - G[7]
    dz = rz - G[8]
    return _dist_and_rate(dx, dz, -rz, rx)


@njit(cache=True)
def four_bar_joint(G, q3):
    """Rocker/link joint R in the arm frame and dR/dq3 (analytic, from the
    two circle constraints |R - P| = a, |R - K| = b)."""
    kx, kz = _rot(q3, G[21], G[22])
    Kx = G[9] + kx
    Kz = kz
    dKx, dKz = -kz, kx
    Px, Pz = G[14], G[15]
    a, b, br = G[16], G[17], G[18]
    ex = Kx - Px
    ez = Kz - Pz
    d2 = ex * ex + ez * ez
    d = math.sqrt(d2)
    # distance from P along P->K to the chord, and half chord
    s = (a * a - b * b + d2) / (2.0 * d)
    h2 = a * a - s * s
    h = math.sqrt(h2) if h2 > 0.0 else 0.0
    ux, uz = ex / d, ez / d
    Rx = Px + s * ux - br * h * uz
    Rz = Pz + s * uz + br * h * ux
    # implicit derivative: (R-P).dR = 0, (R-K).(dR - dK) = 0
    a11, a12 = Rx - Px, Rz - Pz
    a21, a22 = Rx - Kx, Rz - Kz
    rhs2 = a21 * dKx + a22 * dKz
    det = a11 * a22 - a12 * a21
    dRx = (0.0 * a22 - a12 * rhs2) / det
    dRz = (a11 * rhs2 - a21 * 0.0) / det
    return Rx, Rz, dRx, dRz


@njit(cache=True)
def bucket_cylinder(G, q3):
    """(L3, dL3/dq3): bucket cylinder from its base on the arm to the
    rocker/link joint."""
    Rx, Rz, dRx, dRz = four_bar_joint(G, q3)
    return _dist_and_rate(Rx - G[12], Rz - G[13], dRx, dRz)


@njit(cache=True)
def cylinder_lengths(G, q):
    L = np.empty(3)
    J = np.empty(3)
    L[0], J[0] = boom_cylinder(G, q[0])
    L[1], J[1] = arm_cylinder(G, q[1])
    L[2], J[2] = bucket_cylinder(G, q[2])
    return L, J


@njit(cache=True)
def tooth_tip(G, q):
    """Tooth tip position (machine frame) and its Jacobian d(x, z)/dq (2x3)."""
    p1 = q[0]
    p2 = q[0] + q[1]
    p3 = p2 + q[2]
    w1 = _rot(p1, G[4], 0.0)
    w2 = _rot(p2, G[9], 0.0)
    w3 = _rot(p3, G[19], G[20])
    x = G[0] + w1[0] + w2[0] + w3[0]
    z = G[1] + w1[1] + w2[1] + w3[1]
    J = np.empty((2, 3))
    sx = w1[0] + w2[0] + w3[0]
    sz = w1[1] + w2[1] + w3[1]
    J[0, 0], J[1, 0] = -sz, sx
    sx -= w1[0]
    sz -= w1[1]
    J[0, 1], J[1, 1] = -sz, sx
    J[0, 2], J[1, 2] = -w3[1], w3[0]
    return x, z, J


@njit(cache=True)
def dynamics(G, q, qd, payload):
    """Mass matrix M (3x3), velocity-product forces h (3) and gravity forces
    g (3) of the chain: M qdd + h = g + tau. ``payload`` [kg] sits at the
    bucket's CoM.

    Called in every residual: one array holds M, h, g and the working
    vectors (views of it; a small array each cost as much as the
    arithmetic), and each absolute link angle's cosine and sine are taken
    once."""
    S = np.zeros(39)
    M = S[0:9].reshape((3, 3))
    h = S[9:12]
    gq = S[12:15]
    cph = S[15:18]                          # cos, sin of the absolute link angles
    sph = S[18:21]
    om = S[21:24]                           # absolute link rates
    wx = S[24:27]                           # world vectors: links before i, then CoM of i
    wz = S[27:30]
    Jx = S[30:33]                           # Jacobian of link i's CoM
    Jz = S[33:36]
    lx = S[36:39]                           # link vectors in their frames (x only)
    phi = q[0]
    for k in range(3):
        if k > 0:
            phi = phi + q[k]
        cph[k] = math.cos(phi)
        sph[k] = math.sin(phi)
    om[0] = qd[0]
    om[1] = qd[0] + qd[1]
    om[2] = om[1] + qd[2]
    lx[0] = G[4]
    lx[1] = G[9]
    grav = G[38]
    for i in range(3):
        m = G[23 + 4 * i] + (payload if i == 2 else 0.0)
        cx, cz, inertia = G[24 + 4 * i], G[25 + 4 * i], G[26 + 4 * i]
        for k in range(i + 1):
            if k < i:
                wx[k], wz[k] = _rot_cs(cph[k], sph[k], lx[k], 0.0)
            else:
                wx[k], wz[k] = _rot_cs(cph[k], sph[k], cx, cz)
        # Jacobian of the CoM: column j = perp(sum_{k=j..i} w_k)
        Jx[:] = 0.0
        Jz[:] = 0.0
        for j in range(i + 1):
            sx = 0.0
            sz = 0.0
            for k in range(j, i + 1):
                sx += wx[k]
                sz += wz[k]
            Jx[j] = -sz
            Jz[j] = sx
        # centripetal acceleration of the CoM at qdd = 0
        ax = 0.0
        az = 0.0
        for k in range(i + 1):
            ax -= om[k] * om[k] * wx[k]
            az -= om[k] * om[k] * wz[k]
        for r in range(3):
            for c in range(3):
                M[r, c] += m * (Jx[r] * Jx[c] + Jz[r] * Jz[c])
                if r <= i and c <= i:
                    M[r, c] += inertia
            h[r] += m * (Jx[r] * ax + Jz[r] * az)
            gq[r] += -m * grav * Jz[r]
    return M, h, gq
