"""The external load on each cylinder of an excavator, quasi-static: the
force the cylinder(s) of joint i must exert to hold the linkage against
gravity (payload included) and a tip force::

    F_i = -(g_i(q, payload) + (J_tip^T F_tip)_i) / (n_i dL_i/dq_i)

(``g`` the gravity forces of :func:`hydrasim.mechanics.kinematics.dynamics`,
``n_i`` cylinders on joint i). It is what a surrogate actuator can be given
as its load in a forward model, where no chamber pressure exists."""
from __future__ import annotations

import numpy as np
from numba import njit

from hydrasim.mechanics import kinematics as K


@njit(cache=True)
def static_loads(G, q, fx, fz, payload, n_cyl):
    """Per-cylinder load [N] (extension positive) at joint angles q [rad];
    ``n_cyl`` a float array of the cylinders per joint."""
    _, dLdq = K.cylinder_lengths(G, q)
    _, _, J = K.tooth_tip(G, q)
    _, _, g = K.dynamics(G, q, np.zeros(3), payload)
    return -(g + J.T @ np.array([fx, fz])) / (n_cyl * dLdq)


def cylinders_per_joint(circuit, linkage: str = "att") -> np.ndarray:
    """How many cylinder components share each joint's linkage node."""
    counts = []
    for j in ("boom", "arm", "bucket"):
        n = 0
        for node in circuit.physical_nodes():
            members = dict(node.members)
            if members.get(linkage) == f"{j}_cyl":
                n = sum(1 for c, _ in node.members
                        if circuit.component(c).type_name == "cylinder")
        counts.append(max(n, 1))
    return np.array(counts, float)
