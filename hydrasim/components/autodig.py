"""AutoDig: force-based digging control of an excavator (after the AutoDig
controller of Cannon & Singh's automated excavation): cylinder pressures
and the tip's height map to boom, arm and bucket valve commands so that the
bucket follows the soil without stalling."""
from __future__ import annotations

import math

from numba import njit

from hydrasim.components.base import (SIGNAL_IN, SIGNAL_OUT, Component, Output, Param, Port,
                                      State, register)
from hydrasim.numerics import smooth_clip, smooth_pos

CORNER = 0.02          # half-width of the rounded limits of the commands
TRIGGER_WIDTH = 0.01   # m of arm cylinder travel over which the exit phase triggers
LATCH = 20.0           # self-reinforcement of the phase trigger (latches the exit)
CURL_GAIN = 5.0        # 1/rad: exit curl command per rad the bucket is short of its end angle
CLEAR_DEPTH = 1e-3     # m: the tip counts as out of the ground above this depth


@njit(cache=True)
def autodig_kernel(t, y, yp, res, w, P, I):
    z_tip, bucket_abs, p_cap, p_rod, arm_x = w[I[0]], w[I[1]], w[I[2]], w[I[3]], w[I[4]]
    depth = w[I[5]]
    s = I[9]
    o = I[10]
    (z_dig, k_depth, boom_down, f_ref, f_span, k_force, arm_speed, arm_min, band, curl,
     arm_end, bucket_end, boom_exit, a_cap, a_rod, tau, arm_yield, tau_f) = (
        P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], P[8], P[9], P[10], P[11], P[12],
        P[13], P[14], P[15], P[16], P[17])
    force = a_cap * p_cap - a_rod * p_rod
    # the law acts on the low-passed force: the arm's oil-column mode (3-4 Hz)
    # would otherwise drive a limit cycle through the boom
    force_f = y[s + 1]
    res[s + 1] = tau_f * yp[s + 1] - (force - force_f)
    excess = smooth_pos((force_f - f_ref) / f_span, CORNER)
    above = z_tip - z_dig
    # depth seeking yields to the force: pushing down against a soil that
    # already stops the arm would deadlock the dig
    yield_ = smooth_clip(1.0 - excess, 0.0, 1.0, CORNER)
    boom_dig = smooth_clip(-k_depth * above * yield_ + k_force * excess, -boom_down, 1.0, CORNER)
    reach = smooth_clip(1.0 - above / band, arm_min, 1.0, CORNER)
    arm_dig = arm_speed * reach * (1.0 - arm_yield * smooth_clip(excess, 0.0, 1.0, CORNER))
    bucket_dig = smooth_clip(curl * (1.0 + excess), -1.0, 1.0, CORNER)
    phase = y[s]
    # the phase feeds its own trigger, so once started it runs to 1 and stays
    arg = min(max((arm_x - arm_end) / TRIGGER_WIDTH + LATCH * phase, -50.0), 50.0)
    trigger = 1.0 / (1.0 + math.exp(-arg))
    # starts where the trigger passes 1/2 (the arm at arm_end), exactly still
    # below 0.45 (the arm more than 2 mm short of it), runs to 1 and holds
    res[s] = tau * yp[s] - 2.0 * smooth_pos(trigger - 0.5, 0.05) * (1.0 - phase)
    bucket_exit = smooth_clip(CURL_GAIN * (bucket_abs - bucket_end), 0.0, 1.0, CORNER)
    ph = min(max(phase, 0.0), 1.0)
    # time spent out of the ground in the exit phase: the dig is over
    res[s + 2] = yp[s + 2] - ph * smooth_clip(1.0 - depth / CLEAR_DEPTH, 0.0, 1.0, CORNER)
    w[I[6]] = (1.0 - ph) * boom_dig + ph * boom_exit
    w[I[7]] = (1.0 - ph) * arm_dig
    w[I[8]] = (1.0 - ph) * bucket_dig + ph * bucket_exit
    w[o] = force
    w[o + 1] = excess
    w[o + 2] = force_f


@register
class AutoDig(Component):
    """Force-based digging controller for an excavator with open-centre
    valves (commands in -1..1; boom + raises, arm + pulls in, bucket +
    curls, as in ``circuits/excavator_20t.yaml``).

    Ports (signal in): ``tip_z`` tooth tip height [m] (the linkage's
    ``tip_z``); ``bucket_abs`` [rad] (the linkage's); ``arm_p_cap``,
    ``arm_p_rod`` arm cylinder pressures [Pa] (pressure sensors);
    ``arm_x`` arm cylinder position [m] (a position sensor on its rod);
    ``depth`` the tip's depth below the surface [m] (``fee_soil``'s).
    Ports (signal out): ``boom``, ``arm``, ``bucket`` valve commands.
    States: ``phase`` (differential, 0 digging -> 1 leaving the soil);
    ``force_filtered`` F_f [N] (differential, the low-passed arm force);
    ``clear`` [s] (differential, the time the bucket has spent out of the
    ground in the exit phase: the dig is over once it grows; stop a run
    there with ``simulate(..., stop=("autodig.clear", 0.05))``).
    Parameters: ``dig_z`` target tip height [m] (the dig's depth below the
    ground, machine frame); ``depth_gain`` k_z [1/m] (2); ``boom_down``
    largest boom-down command while penetrating (0.5); ``force_ref`` F_ref
    [N], the arm force above which the soil counts as too hard (the
    soil-hardness setting, 150 kN); ``force_span`` F_span [N], the excess
    force that gives a full response (the stiffness setting: small = stiff
    following of the soil, 100 kN); ``force_gain`` k_F (1); ``arm_speed``
    arm command while dragging (1); ``arm_min`` arm command fraction while
    still above the target depth (1: full arm from the start);
    ``penetration_band`` [m] (0.5); ``arm_yield`` y, the arm slow-down at a
    full force excess (0: the arm keeps its stroke);
    ``curl_rate`` bucket command while dragging (0.2); ``arm_end`` [m]: the
    arm cylinder position that ends the drag; ``bucket_end`` [rad]: the
    bucket angle ``bucket_abs`` at which the exit curl stops; ``boom_exit``
    boom command while leaving (1); ``arm_bore``, ``arm_rod`` [m] (arm
    cylinder); ``phase_time`` tau [s] (0.1); ``force_filter`` tau_f [s]
    (0.15: below the arm's 3-4 Hz oil-column mode, which the force loop
    through the boom would otherwise excite).
    Equations::

        F = A_cap p_cap - A_rod p_rod               (arm cylinder force)
        tau_f dF_f/dt = F - F_f                     (low-passed force)
        e = max((F_f - F_ref)/F_span, 0)            (excess force, rounded)
        h = z_tip - dig_z                           (height above the target depth)
        boom_dig   = clip(-k_z h clip(1 - e, 0, 1) + k_F e, -boom_down, 1)
                                                    (depth seeking yields to the force)
        arm_dig    = arm_speed clip(1 - h/band, arm_min, 1) (1 - y clip(e, 0, 1))
        bucket_dig = clip(curl_rate (1 + e), -1, 1)
        s = sigmoid((arm_x - arm_end)/1 cm + 20 phase)
        tau dphase/dt = 2 max(s - 1/2, 0) (1 - phase)      (latches: runs to 1 once started)
        boom   = (1 - phase) boom_dig + phase boom_exit
        arm    = (1 - phase) arm_dig
        bucket = (1 - phase) bucket_dig + phase clip(5 (bucket_abs - bucket_end), 0, 1)
        dclear/dt = phase clip(1 - depth/1 mm, 0, 1)     (time out of the ground)

    Where the soil resists more than F_ref, the boom rises so that the bucket
    rides up over hard ground instead of stalling at the relief pressure;
    elsewhere the boom holds the tip at the target depth. The boom alone
    relieves the arm by default (y = 0, arm_min = 1): on an open-centre valve
    the spool stroke sets the pressure the arm can build, so slowing the arm
    command under load takes away the force it needs and stalls the dig
    (docs/control.md).
    Outputs: ``arm_force`` [N], ``excess`` (e), ``arm_force_filtered`` [N].
    """
    type_name = "autodig"
    ports = (Port("tip_z", SIGNAL_IN, "tooth tip height [m]"),
             Port("bucket_abs", SIGNAL_IN, "bucket angle from the horizontal [rad]"),
             Port("arm_p_cap", SIGNAL_IN, "arm cylinder cap pressure [Pa]"),
             Port("arm_p_rod", SIGNAL_IN, "arm cylinder rod pressure [Pa]"),
             Port("arm_x", SIGNAL_IN, "arm cylinder position [m]"),
             Port("depth", SIGNAL_IN, "tooth tip depth below the surface [m]"),
             Port("boom", SIGNAL_OUT, "boom valve command"),
             Port("arm", SIGNAL_OUT, "arm valve command"),
             Port("bucket", SIGNAL_OUT, "bucket valve command"))
    params = (Param("dig_z", "m", None, "target tip height (depth of the dig)"),
              Param("depth_gain", "1/m", 2.0, "boom command per m above the target", "positive"),
              Param("boom_down", "1", 0.5, "largest boom-down command", "positive"),
              Param("force_ref", "N", 150e3, "arm force above which the soil is too hard",
                    "positive"),
              Param("force_span", "N", 100e3, "excess force for a full response", "positive"),
              Param("force_gain", "1", 1.0, "boom command per unit excess force",
                    "nonnegative"),
              Param("arm_speed", "1", 1.0, "arm command while dragging", "positive"),
              Param("arm_min", "1", 1.0, "arm command fraction above the target depth",
                    "nonnegative"),
              Param("penetration_band", "m", 0.5, "height over which the arm speeds up",
                    "positive"),
              Param("curl_rate", "1", 0.2, "bucket command while dragging"),
              Param("arm_end", "m", None, "arm cylinder position that ends the drag"),
              Param("bucket_end", "rad", None, "bucket angle at which the exit curl stops"),
              Param("boom_exit", "1", 1.0, "boom command while leaving the soil"),
              Param("arm_bore", "m", None, "arm cylinder bore", "positive"),
              Param("arm_rod", "m", None, "arm cylinder rod diameter", "positive"),
              Param("phase_time", "s", 0.1, "time constant of the phase switch", "positive"),
              Param("arm_yield", "1", 0.0, "arm slow-down at a full force excess",
                    "nonnegative"),
              Param("force_filter", "s", 0.15, "time constant of the arm force filter",
                    "positive"))
    states = (State("phase", "1", "diff", 1.0, "0 digging, 1 leaving the soil"),
              State("force_filtered", "N", "diff", 1e4, "low-passed arm force"),
              State("clear", "s", "diff", 1e-2, "time out of the ground after the dig"))
    outputs = (Output("arm_force", "N", "arm cylinder force"),
               Output("excess", "1", "excess force over the reference, in spans"),
               Output("arm_force_filtered", "N", "low-passed arm force F_f"))
    kernel = autodig_kernel

    def validate(self):
        if self["arm_rod"] >= self["arm_bore"]:
            return [("arm_rod", "the rod must be thinner than the bore")]
        for key in ("arm_min", "arm_yield"):
            if self[key] > 1.0:
                return [(key, f"{key} is a fraction of the arm command: 0..1")]
        return []

    def initial_states(self, fluid):
        return [0.0, 0.0, 0.0]

    def pack(self, fluid):
        a_cap = math.pi / 4 * self["arm_bore"] ** 2
        a_rod = a_cap - math.pi / 4 * self["arm_rod"] ** 2
        return [self["dig_z"], self["depth_gain"], self["boom_down"], self["force_ref"],
                self["force_span"], self["force_gain"], self["arm_speed"], self["arm_min"],
                self["penetration_band"], self["curl_rate"], self["arm_end"],
                self["bucket_end"], self["boom_exit"], a_cap, a_rod, self["phase_time"],
                self["arm_yield"], self["force_filter"]]
