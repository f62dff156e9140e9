"""Valves closed, no friction: the attachment swings on its oil columns and
its total energy (motion + gravity + oil compression + ambient on the rod
faces) stays put over 10 s. The oil energy uses the closed-chamber law
p = p0 - beta ln(V/V0), independent of the solver."""
import math

import numpy as np

import hydrasim
from hydrasim.mechanics import load_linkage
from tests.conftest import ROOT, circuit
from tests.mechanics.test_linkage import _energy

LINKAGE = ROOT / "linkage" / "excavator_20t.yaml"
BETA = 1.5e9
CYLS = {"boom_cyl": (0.120, 0.085, 1.30, 2), "arm_cyl": (0.135, 0.095, 1.49, 1),
        "bucket_cyl": (0.115, 0.080, 1.12, 1)}


def test_energy_of_the_closed_machine_is_conserved():
    lk = load_linkage(LINKAGE)
    q0 = np.radians([20.0, -70.0, -50.0])
    L, dL = lk.lengths(q0)
    _, _, g = lk.dynamics(q0, np.zeros(3))
    comps, conns = [], []
    for i, (name, (D, d, stroke, n)) in enumerate(CYLS.items()):
        a_a, a_b = math.pi * D * D / 4, math.pi * (D * D - d * d) / 4
        # chamber pressures for 1.2 x the static cylinder force: the machine swings
        f = 1.2 * (-g[i] / dL[i] / n)
        if f >= 0:
            p_rod = 2e6
            p_cap = (f + p_rod * a_b + 101325 * (a_a - a_b)) / a_a
        else:
            p_cap = 2e6
            p_rod = (p_cap * a_a - 101325 * (a_a - a_b) - f) / a_b
        for k in range(n):
            nm = name if k == 0 else f"{name}_{k + 1}"
            comps.append(f"  {nm}: {{type: cylinder, bore: {D}, rod_diameter: {d}, stroke: {stroke},"
                         f" dead_volume_A: 0.3 L, dead_volume_B: 0.3 L, p_A_init: {p_cap:.6g},"
                         f" p_B_init: {p_rod}}}")
        comps.append(f"  {name}_hA: {{type: volume, volume: {1.5 * n} L}}")
        comps.append(f"  {name}_hB: {{type: volume, volume: {1.5 * n} L}}")
        members = [name] + [f"{name}_{k + 1}" for k in range(1, n)]
        conns.append(f"  - [{name}_hA.port, {', '.join(m + '.A' for m in members)}]")
        conns.append(f"  - [{name}_hB.port, {', '.join(m + '.B' for m in members)}]")
        conns.append(f"  - [{', '.join(m + '.rod' for m in members)}, att.{name}]")
    text = "\n".join([
        f"fluid: {{bulk_modulus: {BETA}}}",
        "simulation: {t_end: 10 s, output_step: 5 ms, rtol: 1e-9}",
        "components:",
        f"  att: {{type: excavator_linkage, file: {LINKAGE}, boom_angle_init: 20 deg,"
        " arm_angle_init: -70 deg, bucket_angle_init: -50 deg}",
        *comps, "connections:", *conns]) + "\n"
    c = circuit(text)
    r = hydrasim.simulate(c)

    def total(k):
        q = [r[f"att.q_{j}"][k] for j in ("boom", "arm", "bucket")]
        qd = [r[f"att.w_{j}"][k] for j in ("boom", "arm", "bucket")]
        E = _energy(lk, q, qd)
        for name, (D, d, stroke, n) in CYLS.items():
            a_a, a_b, face = math.pi * D * D / 4, math.pi * (D * D - d * d) / 4, math.pi * d * d / 4
            x, x0 = r[f"{name}.x"][k], r[f"{name}.x"][0]
            for side, area, sign, vol0 in (("A", a_a, 1, 0.3e-3 * n + 1.5e-3 * n + n * a_a * x0),
                                           ("B", a_b, -1, 0.3e-3 * n + 1.5e-3 * n
                                            + n * a_b * (stroke - x0))):
                V = vol0 + sign * n * area * (x - x0)
                p0 = r[f"{name}.p_cap" if side == "A" else f"{name}.p_rod"][0]
                E += -p0 * (V - vol0) + BETA * (V * math.log(V / vol0) - V + vol0)
                # the chamber obeys the closed-volume law
                p = r[f"{name}.p_cap" if side == "A" else f"{name}.p_rod"][k]
                assert abs(p - (p0 - BETA * math.log(V / vol0))) < 1e-5 * max(p0, 1e6)
            E += n * 101325 * face * (x - x0)
        return E

    E = np.array([total(k) for k in range(0, len(r.t), 20)])
    swing = max(np.ptp(r["att.q_boom"]), np.ptp(r["att.q_arm"]), np.ptp(r["att.q_bucket"]))
    assert swing > np.radians(0.05)                         # it really swings
    ke_max = max(_energy(lk, [r[f"att.q_{j}"][k] for j in ("boom", "arm", "bucket")],
                         [r[f"att.w_{j}"][k] for j in ("boom", "arm", "bucket")])
                 - _energy(lk, [r[f"att.q_{j}"][k] for j in ("boom", "arm", "bucket")], [0, 0, 0])
                 for k in range(0, len(r.t), 20))
    assert ke_max > 10.0                                    # joules of motion exchanged
    assert np.ptp(E) < 1e-3 * ke_max                        # drift < 0.1 % of the swing energy
