"""Random valid circuits from the component library, and the conservation
checks they must pass (volume and energy), for tests/robustness/test_random_circuits.py
and by-hand runs (``python -m tests.robustness.random_circuits 200``)."""
from __future__ import annotations

import math
import sys

import numpy as np
import yaml

import hydrasim
from hydrasim import energy
from hydrasim.assembly.dispatch import CAPACITIVE
from hydrasim.components.base import HYDRAULIC
from hydrasim.fluid import compliance

#: components that only dissipate: power drawn >= 0 at every instant
PASSIVE = ("orifice", "check_valve", "relief_valve", "servo_valve")


def _u(rng, lo, hi, log=False):
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))) if log else rng.uniform(lo, hi))


def random_circuit(seed: int) -> dict:
    """A circuit document: 1-2 pumps with their relief and supply volume,
    each feeding 1-2 branches: a servo valve driving a cylinder with a mass
    (through 0-2 hoses per side, optional port relief), or an orifice chain
    with volumes ending in a check valve to tank."""
    rng = np.random.default_rng(seed)
    comps: dict = {"tank": {"type": "tank"}}
    conns: list = []
    tank_ports = ["tank.port"]
    for k in range(int(rng.integers(1, 3))):
        pump, sup, rel = f"pump{k}", f"supply{k}", f"relief{k}"
        disp = _u(rng, 5, 60, log=True)
        comps[pump] = {"type": "fixed_pump", "displacement": f"{disp:.4g} cm^3/rev",
                       "speed": f"{_u(rng, 800, 2200):.0f} rpm",
                       "leakage": float(rng.choice([0.0, 1e-12]))}
        q_pump = disp * 1e-6 * 2200 / 60
        comps[sup] = {"type": "volume", "volume": f"{_u(rng, 0.1, 2, log=True):.4g} L"}
        comps[rel] = {"type": "relief_valve", "cracking_pressure": f"{_u(rng, 8, 30):.4g} MPa",
                      "max_flow": f"{2 * q_pump * 60e3:.4g} L/min",
                      "time_constant": f"{rng.choice([0, 1, 3])} ms"}
        supply_ports = [f"{pump}.outlet", f"{sup}.port", f"{rel}.P"]
        tank_ports += [f"{pump}.inlet", f"{rel}.T"]
        for j in range(int(rng.integers(1, 3))):
            b = f"b{k}{j}"
            if rng.random() < 0.6:
                bore = _u(rng, 40, 120)
                comps[f"{b}_valve"] = {
                    "type": "servo_valve", "spool_stroke": "1 mm",
                    "natural_frequency": f"{_u(rng, 40, 150):.0f} Hz", "damping": 0.7,
                    "rated_flow": f"{_u(rng, 10, 80):.3g} L/min", "rated_pressure_drop": "7 MPa",
                    "leakage_area": f"{_u(rng, 1e-10, 1e-8, log=True):.3g} m^2"}
                stroke = _u(rng, 0.2, 1.0)
                comps[f"{b}_cyl"] = {
                    "type": "cylinder", "bore": f"{bore:.4g} mm",
                    "rod_diameter": f"{bore * _u(rng, 0.4, 0.7):.4g} mm",
                    "stroke": f"{stroke:.4g} m",
                    "dead_volume_A": f"{_u(rng, 0.02, 0.3):.3g} L",
                    "dead_volume_B": f"{_u(rng, 0.02, 0.3):.3g} L",
                    "viscous_friction": f"{_u(rng, 100, 5000, log=True):.4g} N*s/m",
                    "coulomb_friction": f"{_u(rng, 0, 500):.4g} N",
                    "x_init": f"{stroke * _u(rng, 0.2, 0.8):.4g} m"}
                comps[f"{b}_load"] = {"type": "mass", "mass": f"{_u(rng, 20, 2000, log=True):.4g} kg",
                                      "gravity": float(rng.choice([0.0, -9.81]))}
                if rng.random() < 0.5:
                    comps[f"{b}_cmd"] = {"type": "sine", "frequency": f"{_u(rng, 0.3, 3):.3g} Hz",
                                         "amplitude": _u(rng, 0.1, 1.0)}
                else:
                    comps[f"{b}_cmd"] = {"type": "step", "initial": 0,
                                         "final": float(rng.choice([-1, -0.5, 0.3, 1])),
                                         "time": f"{_u(rng, 0.05, 0.5):.3g} s"}
                supply_ports.append(f"{b}_valve.P")
                tank_ports.append(f"{b}_valve.T")
                for side, cyl_port in (("A", "A"), ("B", "B")):
                    prev = f"{b}_valve.{side}"
                    for h in range(int(rng.integers(0, 3))):
                        hose = f"{b}_hose{side}{h}"
                        comps[hose] = {"type": "hose", "length": f"{_u(rng, 0.5, 4):.3g} m",
                                       "diameter": f"{rng.choice([10, 12, 16, 19])} mm"}
                        conns.append([prev, f"{hose}.A"])
                        prev = f"{hose}.B"
                    end = [prev, f"{b}_cyl.{cyl_port}"]
                    if side == "A" and rng.random() < 0.4:
                        comps[f"{b}_port_relief"] = {
                            "type": "relief_valve", "cracking_pressure": f"{_u(rng, 10, 35):.4g} MPa",
                            "max_flow": "100 L/min", "time_constant": "2 ms"}
                        end.append(f"{b}_port_relief.P")
                        tank_ports.append(f"{b}_port_relief.T")
                    conns.append(end)
                conns.append([f"{b}_cyl.rod", f"{b}_load.port"])
                conns.append([f"{b}_cmd.out", f"{b}_valve.cmd"])
            else:
                prev_ports = supply_ports
                n = int(rng.integers(1, 4))
                for s in range(n):
                    ori, vol = f"{b}_ori{s}", f"{b}_vol{s}"
                    comps[ori] = {"type": "orifice", "area": f"{_u(rng, 0.5, 20, log=True):.3g} mm^2"}
                    comps[vol] = {"type": "volume", "volume": f"{_u(rng, 0.05, 1, log=True):.3g} L"}
                    prev_ports.append(f"{ori}.A")
                    if prev_ports is not supply_ports:
                        conns.append(prev_ports)
                    prev_ports = [f"{ori}.B", f"{vol}.port"]
                chk = f"{b}_check"
                comps[chk] = {"type": "check_valve", "area": f"{_u(rng, 2, 30):.3g} mm^2",
                              "cracking_pressure": f"{_u(rng, 0.05, 2):.3g} MPa"}
                conns.append(prev_ports + [f"{chk}.A"])
                tank_ports.append(f"{chk}.B")
        conns.insert(0, {"node": sup, "ports": supply_ports})
    conns.insert(0, {"node": "tank", "ports": tank_ports})
    return {"name": f"random_{seed}",
            "fluid": {"air_fraction": float(rng.choice([0.0, 0.0, 0.005]))},
            "simulation": {"t_end": "0.6 s", "output_step": "0.02 ms", "rtol": 1e-8},
            "components": comps, "connections": conns}


def _node_compression(model, result):
    """Per capacitive hydraulic node: C(t) [m^3/Pa], the pressure state [Pa]
    and the pressure [Pa]."""
    fl = model.arrays[0]
    w = result._compute_w() if result._w is None else result._w
    out = []
    for nd in model.nodes:
        if nd.node.kind != HYDRAULIC or nd.kind != CAPACITIVE:
            continue
        b = nd.w_base
        p = w[:, b]
        c = np.array([w[k, b + 2] * compliance(fl, p[k]) + w[k, b + 3] for k in range(len(p))])
        out.append((nd.node.name, c, result._y[:, nd.y_index], p))
    return out


def _stieltjes(f, y):
    """int f dy by the trapezoid rule in y (telescopes: robust to fast
    transients between samples)."""
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(y)))


def conservation(result) -> dict:
    """Volume and energy balances of a run, each as a relative error.

    volume: oil drawn from the tank = oil stored by compression (sum of
      int C dp over the nodes) + rod volume pushed out (A_rod dx per cylinder);
      relative to the oil the pumps delivered.
    energy: sum over components of the energy they drew (from their own
      flows and forces, hydrasim.energy) + compression energy stored
      (sum of int p C dp) + kinetic energy gained (m v^2 / 2 per body) = 0;
      relative to the energy the pumps delivered.
    passivity: the most negative power drawn by a passive element, relative
      to the largest pump power (>= 0 up to solver tolerance)."""
    model = result.model
    t = result.t
    comps = model.circuit.components
    nodes = _node_compression(model, result)
    stored = sum(_stieltjes(c, y) for _, c, y, _ in nodes)
    rod = 0.0
    for name, c in comps.items():
        if c.type_name == "cylinder":
            rod += c.areas()[2] * (result[f"{name}.x"][-1] - result[f"{name}.x"][0])
    drawn = result["tank.volume"][0] - result["tank.volume"][-1]
    pumped = sum(np.trapezoid(np.abs(result[f"{n}.q"]), t) for n, c in comps.items()
                 if c.type_name == "fixed_pump")
    acc, parts = energy.audit(result)
    e_comp = sum(_stieltjes(p * c, y) for _, c, y, p in nodes)
    w = result._w
    ke = 0.0
    for nd in model.nodes:
        if nd.node.kind != HYDRAULIC:
            m = w[0, nd.w_base + 3]
            v = w[:, nd.w_base + 1]
            ke += 0.5 * m * (v[-1] ** 2 - v[0] ** 2)
    e_pump = -sum(acc.energy[n] for n, c in comps.items() if c.type_name == "fixed_pump")
    p_pump = max(np.max(np.abs(parts.power[n])) for n, c in comps.items()
                 if c.type_name == "fixed_pump")
    worst = min(min(np.min(parts.power[n]) for n, c in comps.items() if c.type_name in PASSIVE),
                0.0)
    return {"volume": abs(drawn - stored - rod) / pumped,
            "energy": abs(sum(acc.energy.values()) + e_comp + ke) / e_pump,
            "passivity": -worst / p_pump,
            "pumped_L": pumped * 1e3, "pump_energy_J": e_pump}


def run(seed: int) -> tuple[str, dict | str]:
    """('ok', conservation figures) or ('failed', the solver's explanation)."""
    doc = random_circuit(seed)
    c = hydrasim.loads_circuit(yaml.safe_dump(doc, sort_keys=False), f"random_{seed}.yaml")
    try:
        r = hydrasim.simulate(c)
    except hydrasim.SolverError as exc:
        return "failed", str(exc)
    return "ok", conservation(r)


if __name__ == "__main__":  # pragma: no cover
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 50
    worst = {"volume": 0.0, "energy": 0.0, "passivity": 0.0}
    fails = []
    for s in range(n):
        status, info = run(s)
        if status == "failed":
            fails.append((s, info.splitlines()[0][:160]))
            continue
        for k in worst:
            worst[k] = max(worst[k], info[k])
        print(s, {k: f"{v:.2e}" for k, v in info.items()})
    print(f"{n} circuits: {n - len(fails)} solved, {len(fails)} failed with an explained error")
    print("worst relative errors:", {k: f"{v:.2e}" for k, v in worst.items()})
    for s, m in fails:
        print(f"  seed {s}: {m}")
