"""Surrogate actuators of an excavator: one network per joint, trained on
some logs and scored on others with Cannon & Singh's metric (mean absolute
velocity error of the free run, beside the peak velocity)."""
from __future__ import annotations

import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from hydrasim.circuit import Circuit
from hydrasim.fielddata import Log
from hydrasim.surrogate.data import JOINTS, actuator_sequence
from hydrasim.surrogate.net import ActuatorNet, fit

#: Cannon & Singh's test figures (10 digs): mean absolute velocity error and
#: peak velocity [m/s] per actuator (boom, stick = arm, bucket)
PAPER = {"boom": (4.3e-3, 87e-3), "arm": (11.8e-3, 243e-3), "bucket": (18.6e-3, 250e-3)}


@dataclass
class Score:
    joint: str
    log: str
    mae: float            # m/s, mean |v_pred - v_meas| of the free run
    peak: float           # m/s, max |v_meas|
    rms: float            # m/s


def _fit_joint(args):
    circuit, logs, joint, hidden, delays, starts, seed, validation = args
    t0 = time.perf_counter()
    net = fit([actuator_sequence(lg, circuit, joint) for lg in logs], hidden, delays, starts,
              seed, validation=[actuator_sequence(lg, circuit, joint) for lg in validation])
    net.info["joint"] = joint
    net.info["train_seconds"] = time.perf_counter() - t0
    return net


def train(circuit: Circuit, logs: list[Log], joints=JOINTS, hidden: int = 5,
          delays=range(0, 31, 2), starts: int = 4, seed: int = 0,
          workers: int | None = None,
          validation: list[Log] | None = None) -> dict[str, ActuatorNet]:
    """One network per joint on ``logs`` (the joints in parallel processes);
    ``validation`` logs choose among the refined delays (see
    :func:`hydrasim.surrogate.net.fit`)."""
    jobs = [(circuit, logs, j, hidden, list(delays), starts, seed, list(validation or []))
            for j in joints]
    workers = min(workers or os.cpu_count() or 1, len(jobs))
    if workers > 1:
        with ProcessPoolExecutor(workers) as ex:
            nets = list(ex.map(_fit_joint, jobs))
    else:
        nets = [_fit_joint(j) for j in jobs]
    return dict(zip(joints, nets))


def evaluate(nets: dict[str, ActuatorNet], circuit: Circuit, logs: list[Log]) -> list[Score]:
    """Free-run scores of each joint's network on each log."""
    out = []
    for joint, net in nets.items():
        for lg in logs:
            s = actuator_sequence(lg, circuit, joint)
            if abs(s.dt - net.dt) > 1e-9:
                raise ValueError(f"log {lg.name} has a step of {s.dt:g} s; the {joint} network "
                                 f"was trained at {net.dt:g} s")
            out.append(_score(joint, lg.name, net.predict(s.command, s.load, s.velocity[0]),
                              s.velocity))
    return out


def _score(joint: str, log: str, predicted: np.ndarray, measured: np.ndarray) -> Score:
    err = predicted - measured
    return Score(joint, log, float(np.mean(np.abs(err))), float(np.max(np.abs(measured))),
                 float(np.sqrt(np.mean(err ** 2))))


@dataclass
class StaticMap:
    """The reference the networks must beat: a delayed static gain,
    ``v_k = k u_{k-d} + b``, fitted by least squares on the same logs (best
    delay of 0..30 samples): what is left without any dynamics."""
    gain: float
    bias: float
    delay: int

    def predict(self, command) -> np.ndarray:
        u = np.asarray(command, float)
        shifted = np.concatenate([np.full(self.delay, u[0]), u[:len(u) - self.delay]])
        return self.gain * shifted + self.bias


def static_maps(circuit: Circuit, logs: list[Log], joints=JOINTS,
                delays=range(0, 31)) -> dict[str, StaticMap]:
    out = {}
    for joint in joints:
        seqs = [actuator_sequence(lg, circuit, joint) for lg in logs]
        v = np.concatenate([s.velocity for s in seqs])
        best = None
        for d in delays:
            u = np.concatenate([StaticMap(1.0, 0.0, d).predict(s.command) for s in seqs])
            A = np.column_stack([u, np.ones_like(u)])
            (k, b), *_ = np.linalg.lstsq(A, v, rcond=None)
            mae = float(np.mean(np.abs(A @ [k, b] - v)))
            if best is None or mae < best[0]:
                best = (mae, StaticMap(float(k), float(b), int(d)))
        out[joint] = best[1]
    return out


def evaluate_static(maps: dict[str, StaticMap], circuit: Circuit, logs: list[Log]) -> list[Score]:
    out = []
    for joint, m in maps.items():
        for lg in logs:
            s = actuator_sequence(lg, circuit, joint)
            out.append(_score(joint, lg.name, m.predict(s.command), s.velocity))
    return out


def save(nets: dict[str, ActuatorNet], path: str) -> None:
    from hydrasim.result import atomic_write
    atomic_write(path, json.dumps({j: n.to_dict() for j, n in nets.items()}, indent=1))


def load(path: str) -> dict[str, ActuatorNet]:
    with open(path, encoding="utf-8") as f:
        return {j: ActuatorNet.from_dict(d) for j, d in json.load(f).items()}


def table(scores: list[Score]) -> str:
    rows = ["| actuator | log | MAE [mm/s] | peak [mm/s] | MAE / peak | paper: MAE / peak [mm/s] |",
            "|---|---|---|---|---|---|"]
    for s in scores:
        mae, peak = PAPER.get(s.joint, (float("nan"),) * 2)
        rows.append(f"| {s.joint} | {s.log} | {s.mae * 1e3:.1f} | {s.peak * 1e3:.0f} | "
                    f"{100 * s.mae / s.peak:.1f} % | {mae * 1e3:.1f} / {peak * 1e3:.0f} "
                    f"({100 * mae / peak:.1f} %) |")
    return "\n".join(rows)
