"""Double-acting hydraulic cylinder."""
from __future__ import annotations

import math

from numba import njit

from hydrasim.components.base import (HYDRAULIC, TRANSLATIONAL, Component, Output, Param, Port,
                                      State, register)
from hydrasim.numerics import end_stop_force, smooth_clip, smooth_pos


@njit(cache=True)
def friction_force(v, b, f_c, f_s, v_s, v_eps):
    """Viscous + Coulomb + Stribeck friction opposing v [N]::

        F = b v + (F_c + (F_s - F_c) exp(-(v/v_s)^2)) tanh(v/v_eps)
    """
    f = b * v
    if f_c > 0.0 or f_s > 0.0:
        f += (f_c + (f_s - f_c) * math.exp(-(v / v_s) ** 2)) * math.tanh(v / v_eps)
    return f


@njit(cache=True)
def seal_friction(f_p, p_a, p_b):
    """The seals' pressure share of the Coulomb and breakaway friction [N]:
    f_p (p_A + p_B), gauge chamber pressures [Pa] (none below atmosphere)."""
    return f_p * (smooth_pos(p_a, 1e3) + smooth_pos(p_b, 1e3))


def sliding_friction(v, p_a, p_b, law) -> float:
    """The friction [N] of :meth:`Cylinder.friction_law` ``law`` at speed v
    [m/s] and gauge chamber pressures p_A, p_B [Pa] (as the cylinder's
    kernel: :func:`seal_friction` added to F_c and F_s)."""
    b, f_c, f_s, v_s, v_eps, f_p = law
    if f_p > 0.0:
        seal = seal_friction(f_p, p_a, p_b)
        f_c, f_s = f_c + seal, f_s + seal
    return friction_force(v, b, f_c, f_s, v_s, v_eps)


@njit(cache=True)
def lugre(v, z, b, f_c, f_s, v_s, sigma0, sigma1):
    """LuGre friction: the bristle deflection's rate dz/dt [m/s] and the
    friction force opposing v [N]::

        g(v)  = F_c + (F_s - F_c) exp(-(v/v_s)^2)
        dz/dt = v - sigma0 |v| z / g(v)
        F     = sigma0 z + sigma1 dz/dt + b v

    Sliding at a steady v, z = g(v) sign(v) / sigma0 and F = g(v) sign(v) + b v
    (the Stribeck curve); at rest dz/dt = 0, so the bristles hold any force
    below the breakaway F_s with a deflection F / sigma0 and nothing creeps."""
    # a fit may take the friction to nought: the bristles then hold nothing
    g = max(f_c + (f_s - f_c) * math.exp(-(v / v_s) ** 2), 1e-6)
    zdot = v - sigma0 * abs(v) * z / g
    return zdot, sigma0 * z + sigma1 * zdot + b * v


@njit(cache=True, inline="always")
def cylinder_kernel(t, y, yp, res, w, P, I):
    na = I[0]
    nb = I[1]
    m = I[2]
    o = I[4]
    a_a, a_b, stroke, vd_a, vd_b, m_p, b, f_c, f_s, v_s, v_eps = (
        P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], P[8], P[9], P[10])
    k_leak, k_stop, c_stop, p_amb, a_face, chambers = P[11], P[12], P[13], P[14], P[15], P[16]
    sigma0, sigma1 = P[17], P[18]
    s = I[3]
    x = w[m]
    v = w[m + 1]
    p_a = w[na]
    p_b = w[nb]
    # chamber volumes, kept positive beyond the stops (stiff stops keep it tiny)
    eps_x = 1e-6 * stroke
    vol_a = vd_a + a_a * smooth_pos(x, eps_x)
    vol_b = vd_b + a_b * smooth_pos(stroke - x, eps_x)
    q_leak = k_leak * (p_a - p_b)
    f_p = P[22]
    if f_p > 0.0:                            # seals pressed harder by the chamber pressures
        p_seal = seal_friction(f_p, p_a - p_amb, p_b - p_amb)
        f_c += p_seal
        f_s += p_seal
    w[na + 1] += -a_a * v - q_leak
    w[nb + 1] += a_b * v + q_leak
    if chambers > 0.0:
        w[na + 2] += vol_a
        w[nb + 2] += vol_b
    f_hyd = p_a * a_a - p_b * a_b - p_amb * a_face
    if s >= 0:                               # the stick-slip law: own state z
        zdot, f_fric = lugre(v, y[s], b, f_c, f_s, v_s, sigma0, sigma1)
        res[s] = yp[s] - zdot
    else:
        f_fric = friction_force(v, b, f_c, f_s, v_s, v_eps)
    f_stop = end_stop_force(x, v, 0.0, stroke, k_stop, c_stop, eps_x)
    f_cush = 0.0
    l_c = P[19]
    if l_c > 0.0:                            # end cushions: the closing chamber's outflow throttled
        k_lo, k_hi = P[20], P[21]
        fade = 0.1 * l_c
        w_lo = smooth_clip((l_c - x) / fade, 0.0, 1.0, 0.05)
        w_hi = smooth_clip((x - (stroke - l_c)) / fade, 0.0, 1.0, 0.05)
        v_lo = smooth_pos(-v, 1e-4)
        v_hi = smooth_pos(v, 1e-4)
        f_cush = w_lo * k_lo * v_lo * v_lo - w_hi * k_hi * v_hi * v_hi
    w[m + 2] += f_hyd - f_fric + f_stop + f_cush
    w[m + 3] += m_p
    w[o] = p_a
    w[o + 1] = p_b
    w[o + 2] = x
    w[o + 3] = v
    w[o + 4] = f_hyd
    w[o + 5] = f_fric
    w[o + 6] = f_stop
    w[o + 7] = a_a * v + q_leak
    w[o + 8] = a_b * v + q_leak
    w[o + 9] = f_cush


@register
class Cylinder(Component):
    """Double-acting cylinder with compressible chambers, dead volumes, end
    stops, viscous + Coulomb/Stribeck friction (optionally growing with the
    chamber pressures) and internal leakage.

    Ports: ``A`` (cap-side chamber), ``B`` (rod-side chamber), hydraulic;
    ``rod`` (translational: position x = piston travel from fully retracted,
    positive extending).
    States: none of its own, except the bristle deflection ``z`` [m]
    (differential) with the stick-slip law. The chamber pressures are the
    pressures of the nodes at A and B (the chamber volume is that node's
    capacitance); x and v are the states of the rod node.
    Parameters: ``bore`` D and ``rod_diameter`` d [m] (or ``area_A``,
    ``area_B`` [m^2]); ``stroke`` L [m]; ``dead_volume_A``, ``dead_volume_B``
    [m^3] (> 0); ``piston_mass`` [kg] (0); ``viscous_friction`` b
    [N s/m]; ``coulomb_friction`` F_c and ``static_friction`` F_s [N];
    ``friction_pressure`` f_p [N/Pa] (0: seal friction independent of
    pressure); ``stribeck_velocity`` v_s [m/s] (0.02); ``friction_smoothing`` v_eps
    [m/s] (1e-3); ``bristle_stiffness`` sigma0 [N/m] (0: the smoothed law
    below; > 0: the LuGre stick-slip law) and ``bristle_damping`` sigma1
    [N s/m] (0); ``leakage`` [m^3/(s Pa)]; ``end_stop_stiffness`` [N/m]
    (1e9), ``end_stop_damping`` [N s/m] (1e6); ``cushion_length`` [m] (0:
    no cushions) and ``cushion_area`` C_d a [m^2] (2e-5); ``ambient_pressure`` [Pa abs]
    on the rod's outer face (101325; 0 for a gauge-pressure model);
    ``x_init`` [m]; ``p_A_init``, ``p_B_init`` [Pa].
    Equations::

        A_A = pi D^2/4,   A_B = pi (D^2 - d^2)/4
        V_A = V_dA + A_A x,   V_B = V_dB + A_B (L - x)
        Q into node A:  -A_A v - Q_L;   into node B: +A_B v + Q_L;   Q_L = k_L (p_A - p_B)
        (node A then obeys  (V_A / beta_eff) dp_A/dt = sum Q_A, and likewise B)
        F = p_A A_A - p_B A_B - p_amb pi d^2/4 - F_fric(v) + F_stop(x, v)
        F_fric = b v + (F_c + (F_s - F_c) exp(-(v/v_s)^2)) tanh(v/v_eps)
        with f_p > 0 the seals' friction grows with the pressures that press them
        (Simscape Fluids' cylinder friction: F_C = F_pr + f_cfr (p_A + p_B)):
        F_c -> F_c + f_p (p_A + p_B),  F_s -> F_s + f_p (p_A + p_B)
        (gauge pressures, above p_amb; the Stribeck hump F_s - F_c unchanged)
        (near v = 0 this is a damper of F_c / v_eps: a load below F_c creeps at
        v = v_eps artanh(F / F_c); it does not stick)
        with sigma0 > 0, LuGre's bristles instead (Canudas de Wit et al. 1995):
        g(v) = F_c + (F_s - F_c) exp(-(v/v_s)^2),  dz/dt = v - sigma0 |v| z / g(v),
        F_fric = sigma0 z + sigma1 dz/dt + b v
        (sliding: the same Stribeck curve; at rest it holds up to F_s with a
        presliding deflection z = F / sigma0 and no creep)
        F_stop = max(k_s d + c_s d/(d + eps) v_in, 0)   per stop (x < 0, x > L), pushing
                 only; d penetration, v_in speed into the stop (damped both ways)
        with ``cushion_length`` L_c > 0, end cushions (the outflow of the chamber
        that closes is throttled through C_d a over the last L_c of travel,
        quasi-static: the cushion's own volume left out):
        F_cush = w_A rho A_A^3 v_in^2 / (2 (C_d a)^2) - w_B rho A_B^3 v_in^2 / (2 (C_d a)^2)
                 (w_A, w_B: 0 outside, 1 within the zone, faded in over its first tenth;
                 v_in the speed towards that end; the port pressures do not see it)

    ``chamber_volumes`` (true; false: the piston is incompressible and the
    nodes at A and B need a volume of their own, as Hopsan's Q-type cylinder).
    Outputs: ``p_cap``, ``p_rod`` [Pa], ``x`` [m], ``v`` [m/s],
    ``force_hydraulic``, ``force_friction``, ``force_end_stop``, ``force_cushion`` [N],
    ``q_cap`` (into A), ``q_rod`` (out of B) [m^3/s].
    """
    type_name = "cylinder"
    ports = (Port("A", HYDRAULIC, "cap-side chamber"), Port("B", HYDRAULIC, "rod-side chamber"),
             Port("rod", TRANSLATIONAL, "piston rod"))
    params = (Param("bore", "m", float("nan"), "piston diameter", "positive"),
              Param("rod_diameter", "m", float("nan"), "rod diameter", "nonnegative"),
              Param("area_A", "m^2", float("nan"), "cap-side area (instead of bore)", "positive"),
              Param("area_B", "m^2", float("nan"), "rod-side area (instead of rod)", "positive"),
              Param("stroke", "m", None, "stroke", "positive"),
              Param("dead_volume_A", "m^3", None, "dead volume cap side", "positive"),
              Param("dead_volume_B", "m^3", None, "dead volume rod side", "positive"),
              Param("piston_mass", "kg", 0.0, "piston and rod mass", "nonnegative"),
              Param("viscous_friction", "N*s/m", 0.0, "viscous friction", "nonnegative"),
              Param("coulomb_friction", "N", 0.0, "Coulomb friction", "nonnegative"),
              Param("static_friction", "N", float("nan"), "breakaway friction (default Coulomb)",
                    "nonnegative"),
              Param("friction_pressure", "N/Pa", 0.0, "seal friction's growth with the "
                    "chamber pressures: f_p (p_A + p_B) added to the Coulomb and breakaway "
                    "friction (0: none)", "nonnegative"),
              Param("stribeck_velocity", "m/s", 0.02, "Stribeck velocity", "positive"),
              Param("friction_smoothing", "m/s", 1e-3, "tanh width at zero speed", "positive"),
              Param("bristle_stiffness", "N/m", 0.0, "LuGre presliding stiffness sigma0 "
                    "(0: the smoothed Coulomb law; > 0: stick-slip, an own state)",
                    "nonnegative"),
              Param("bristle_damping", "N*s/m", 0.0, "LuGre bristle damping sigma1",
                    "nonnegative"),
              Param("leakage", "m^3/s/Pa", 0.0, "internal leakage A-B", "nonnegative"),
              Param("end_stop_stiffness", "N/m", 1e9, "end-stop stiffness", "positive"),
              Param("end_stop_damping", "N*s/m", 1e6, "end-stop damping", "nonnegative"),
              Param("cushion_length", "m", 0.0, "end cushions: the last travel before each "
                    "stop over which the closing chamber's outflow is throttled (0: none)",
                    "nonnegative"),
              Param("cushion_area", "m^2", 2e-5, "the cushions' throttle, effective area "
                    "C_d a", "positive"),
              Param("ambient_pressure", "Pa", 101325.0, "pressure on the rod face", "nonnegative"),
              Param("chamber_volumes", "", True, "chambers add their volume to the A and B "
                    "nodes (false: incompressible piston, the volume comes from connected "
                    "volumes, like Hopsan's Q-type cylinder)", kind="bool"),
              Param("x_init", "m", float("nan"), "initial piston position"),
              Param("p_A_init", "Pa", float("nan"), "initial cap-side pressure"),
              Param("p_B_init", "Pa", float("nan"), "initial rod-side pressure"))
    outputs = (Output("p_cap", "Pa", "cap-side pressure"), Output("p_rod", "Pa", "rod-side pressure"),
               Output("x", "m", "piston position"), Output("v", "m/s", "piston velocity"),
               Output("force_hydraulic", "N"), Output("force_friction", "N"),
               Output("force_end_stop", "N"),
               Output("q_cap", "m^3/s", "flow into the cap-side port A"),
               Output("q_rod", "m^3/s", "flow out of the rod-side port B"),
               Output("force_cushion", "N", "end cushions' force on the rod"))
    kernel = cylinder_kernel
    capacitive = ("A", "B")

    def validate(self):
        errs = []
        geo = not math.isnan(self["bore"])
        areas = not math.isnan(self["area_A"])
        if geo == areas:
            errs.append(("bore", "give either 'bore' and 'rod_diameter' or 'area_A' and 'area_B'"))
        elif geo:
            if math.isnan(self["rod_diameter"]):
                errs.append(("rod_diameter", "missing 'rod_diameter' (with 'bore')"))
            elif self["rod_diameter"] >= self["bore"]:
                errs.append(("rod_diameter", f"rod diameter {self['rod_diameter']:g} m must be "
                             f"smaller than the bore {self['bore']:g} m"))
        elif math.isnan(self["area_B"]):
            errs.append(("area_B", "missing 'area_B' (with 'area_A')"))
        if self["cushion_length"] >= 0.5 * self["stroke"]:
            errs.append(("cushion_length", f"cushion_length {self['cushion_length']:g} m must "
                         f"be less than half the stroke ({0.5 * self['stroke']:g} m): a cushion "
                         "at each end (typically 20-40 mm)"))
        x0 = self["x_init"]
        if not math.isnan(x0) and not 0.0 <= x0 <= self["stroke"]:
            errs.append(("x_init", f"x_init {x0:g} m is outside the stroke 0..{self['stroke']:g} m"))
        self.states = ()
        if self["bristle_stiffness"] > 0:
            g = self._breakaway()
            if not g > 0:
                errs.append(("bristle_stiffness", "the stick-slip law (bristle_stiffness > 0) "
                             "needs a friction to hold: give coulomb_friction or "
                             "static_friction > 0"))
            else:
                # own state: the bristle deflection, typically F_s / sigma0
                self.states = (State("z", "m", "diff", g / self["bristle_stiffness"],
                                     "LuGre bristle deflection"),)
        return errs

    def _breakaway(self) -> float:
        f_c = self["coulomb_friction"]
        return max(f_c, f_c if math.isnan(self["static_friction"]) else self["static_friction"])

    def fit_fault(self, name: str) -> str | None:
        if name == "bristle_stiffness" and not self.states:
            return ("the stick-slip law adds a state to the model: declare bristle_stiffness "
                    "> 0 in the circuit to fit it (0 is the smoothed Coulomb law)")
        return None

    def areas(self) -> tuple[float, float, float]:
        """(A_A, A_B, rod face area) [m^2]."""
        if not math.isnan(self["bore"]):
            a_a = math.pi * self["bore"] ** 2 / 4
            a_face = math.pi * self["rod_diameter"] ** 2 / 4
            return a_a, a_a - a_face, a_face
        return self["area_A"], self["area_B"], self["area_A"] - self["area_B"]

    def friction_law(self) -> tuple[float, float, float, float, float, float]:
        """(b, F_c, F_s, v_s, v_eps, f_p): the sliding friction this cylinder
        opposes its motion with, :func:`friction_force` of the first five at
        chamber pressures (gauge) p_A, p_B once F_c and F_s have each had
        f_p (p_A + p_B) added (:func:`sliding_friction`; with the stick-slip
        law, its steady sliding curve; at rest it may hold anything up to F_s)."""
        f_c = self["coulomb_friction"]
        f_s = f_c if math.isnan(self["static_friction"]) else self["static_friction"]
        return (self["viscous_friction"], f_c, f_s, self["stribeck_velocity"],
                self["friction_smoothing"], self["friction_pressure"])

    def capacitive_ports(self):
        ports = ("A", "B") if self["chamber_volumes"] else ()
        return ports + ("rod",) if self["piston_mass"] > 0 else ports

    def node_initial(self):
        out = {}
        if not math.isnan(self["x_init"]):
            out["rod"] = {"x": self["x_init"]}
        if not math.isnan(self["p_A_init"]):
            out["A"] = {"p": self["p_A_init"]}
        if not math.isnan(self["p_B_init"]):
            out["B"] = {"p": self["p_B_init"]}
        return out

    def pack(self, fluid):
        a_a, a_b, a_face = self.areas()
        b, f_c, f_s, v_s, v_eps, _ = self.friction_law()
        return [a_a, a_b, self["stroke"], self["dead_volume_A"], self["dead_volume_B"],
                self["piston_mass"], b, f_c, f_s, v_s, v_eps, self["leakage"],
                self["end_stop_stiffness"], self["end_stop_damping"], self["ambient_pressure"],
                a_face, 1.0 if self["chamber_volumes"] else 0.0,
                self["bristle_stiffness"], self["bristle_damping"], self["cushion_length"],
                *self._cushion_gains(fluid), self["friction_pressure"]]

    def _cushion_gains(self, fluid) -> tuple[float, float]:
        """rho A^3 / (2 (C_d a)^2) at the retracting (cap) and the extending
        (rod) end [N s^2/m^2]."""
        a_a, a_b, _ = self.areas()
        k = fluid.density / (2.0 * self["cushion_area"] ** 2)
        return k * a_a ** 3, k * a_b ** 3
