"""The grouped per-component Jacobian against plain finite differences (one
residual call per column), at states along real simulations of every
bundled circuit."""
import pathlib

import numpy as np
import pytest

import hydrasim
from hydrasim.assembly import assemble
from hydrasim.assembly.jacobian import Plan, fd_jacobian, plain_fd_jacobian

ROOT = pathlib.Path(__file__).resolve().parents[2]
#: the tools' outputs beside a circuit (gitignored): not bundled circuits
WRITTEN = (".calibrated.yaml", ".diagnosed.yaml", ".planned.yaml")
CIRCUITS = [p for p in sorted((ROOT / "circuits").glob("*.yaml"))
            + sorted((ROOT / "circuits" / "peer").glob("*.yaml"))
            if not p.name.endswith(WRITTEN)]


def _both(model, plan, t, y, yp, cj):
    w = np.zeros(model.nw)
    scale = model.atol_scale
    Jg = np.zeros((model.n, model.n))
    Jp = np.zeros((model.n, model.n))
    fd_jacobian(t, y, yp, cj, Jg, w, scale, plan.packed, *model.arrays)
    plain_fd_jacobian(t, y, yp, cj, Jp, w, scale, *model.arrays)
    return Jg, Jp


@pytest.mark.parametrize("path", CIRCUITS, ids=lambda p: p.stem)
def test_grouped_jacobian_equals_plain_finite_differences(path):
    model = assemble(hydrasim.load_circuit(path))
    plan = Plan(model)
    whole = Plan(model, partial=False)
    t_end = min(model.circuit.settings.t_end, 2.0)
    r = hydrasim.simulate(model, t_end=t_end)
    for k in np.linspace(0, len(r.t) - 1, 5).astype(int):
        for cj in (0.0, 1e3):
            Jg, Jp = _both(model, plan, float(r.t[k]), r._y[k].copy(), r._yp[k].copy(), cj)
            # per row, relative to the row's largest entry: the two differ only by
            # finite-difference truncation (a part's second-order terms)
            size = np.maximum(np.abs(Jp).max(axis=1, keepdims=True), 1e-300)
            err = np.abs(Jg - Jp) / size
            i, j = np.unravel_index(np.argmax(err), err.shape)
            assert err.max() < 1e-5, (f"t={r.t[k]:g} cj={cj:g}: J[{model.state_names[i]}, "
                                      f"{model.state_names[j]}] grouped {Jg[i, j]:.6g} "
                                      f"plain {Jp[i, j]:.6g}")
            # a group's call evaluating only the components that read its columns
            # gives what evaluating every component gives
            Jw = np.zeros_like(Jg)
            fd_jacobian(float(r.t[k]), r._y[k].copy(), r._yp[k].copy(), cj, Jw,
                        np.zeros(model.nw), model.atol_scale, whole.packed, *model.arrays)
            assert np.max(np.abs(Jg - Jw) / size) < 1e-12
    assert sum(map(len, plan.evaluated)) <= sum(map(len, whole.evaluated))


def test_excavator_needs_few_residual_calls():
    """The return line meets every column, so grouping by rows needed 30
    calls for the 33 states. Per component, the bound is the largest set of
    states one equation reads: a joint's equation of motion reads the three
    joint angles and speeds and its cylinder's two chamber pressures."""
    model = assemble(hydrasim.load_circuit(ROOT / "circuits" / "excavator_20t.yaml"))
    plan = Plan(model)
    assert model.n == 33
    w_boom = model.state_names.index("att.w_boom")
    read = [model.state_names[j] for j in model.row_reads[w_boom]]
    assert sorted(read) == sorted(["att.q_boom", "att.q_arm", "att.q_bucket", "att.w_boom",
                                   "att.w_arm", "att.w_bucket", "boom_cyl_A.p", "boom_cyl_B.p"])
    assert plan.n_groups == len(read) == 8
    # and a group's call evaluates 7-27 of the 42 component rows, 127 of 336 in all
    assert sum(map(len, plan.evaluated)) == 127 and len(model.kernel_owner) == 42
