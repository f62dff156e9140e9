"""The actuator network: its free run against the stated equations, the
teacher-forced Jacobian against finite differences, and training on data
from a known network recovers the delay and predicts unseen sequences."""
import math

import numpy as np
import pytest

from hydrasim.surrogate import ActuatorNet, Sequence, fit
from hydrasim.surrogate import net as N


def _reference(w, hidden, u, f, v0, delay):
    """The module docstring's equations, written out plainly."""
    W1 = np.array(w[:3 * hidden]).reshape(hidden, 3)
    b1, w2, b2 = w[3 * hidden:4 * hidden], w[4 * hidden:5 * hidden], w[5 * hidden]
    v, prev = [], v0
    for k in range(len(u)):
        j = max(k - delay, 0)
        h = [math.tanh(b1[i] + W1[i] @ [u[j], f[j], prev]) for i in range(hidden)]
        prev = float(np.dot(w2, h) + b2)
        v.append(prev)
    return np.array(v)


def test_free_run_follows_the_equations():
    rng = np.random.default_rng(3)
    w = 0.4 * rng.standard_normal(N.n_weights(5))
    u, f = rng.standard_normal(200), rng.standard_normal(200)
    got = N._free_run(w, 5, u, f, 0.1, 7)
    assert np.max(np.abs(got - _reference(w, 5, u, f, 0.1, 7))) < 1e-12


def test_teacher_forced_fit_uses_an_exact_jacobian():
    # the analytic Jacobian inside _teacher_forced against central differences
    rng = np.random.default_rng(1)
    u, f, v = rng.standard_normal((3, 50))
    w0 = 0.3 * rng.standard_normal(N.n_weights(3))
    captured = {}
    real = N.least_squares

    def spy(fun, x0, jac=None, **kw):
        captured["fun"], captured["jac"] = fun, jac
        return real(fun, x0, jac=jac, max_nfev=1, method="lm")
    N.least_squares = spy
    try:
        N._teacher_forced([(u, f, v)], 3, 2, w0)
    finally:
        N.least_squares = real
    fun, jac = captured["fun"], captured["jac"]
    h = 1e-6
    fd = np.column_stack([(fun(w0 + h * e) - fun(w0 - h * e)) / (2 * h)
                          for e in np.eye(len(w0))])
    assert np.max(np.abs(jac(w0) - fd)) < 1e-7


def _sequence(net, seed, n=1500):
    """A record made by a known network: smooth random command and load."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * net.dt
    u = sum(0.5 * np.sin(2 * np.pi * rng.uniform(0.05, 0.6) * t + rng.uniform(0, 6))
            for _ in range(3))
    f = 4e4 * np.sin(2 * np.pi * rng.uniform(0.05, 0.3) * t) + 1e4
    return Sequence(f"s{seed}", net.dt, u, f, net.predict(u, f, 0.0))


def test_training_recovers_a_known_network():
    rng = np.random.default_rng(7)
    w = 0.6 * rng.standard_normal(N.n_weights(5))
    w[2:15:3] = np.clip(w[2:15:3], -0.5, 0.5)      # modest feedback: a stable free run
    truth = ActuatorNet(5, 6, 0.01, w, scale_u=1.5, scale_f=5e4, scale_v=0.2)
    train = [_sequence(truth, s) for s in (1, 2, 3)]
    test = _sequence(truth, 9)
    peak = float(np.max(np.abs(test.velocity)))
    assert peak > 0.01                                    # a real motion to learn
    got = fit(train, hidden=5, delays=range(0, 13, 2), starts=3)
    assert got.delay == 6                                 # 60 ms, as made
    err = got.predict(test.command, test.load, test.velocity[0]) - test.velocity
    assert np.mean(np.abs(err)) < 0.01 * peak             # unseen sequence, free run


def test_network_round_trips_through_a_dict():
    rng = np.random.default_rng(0)
    net = ActuatorNet(5, 4, 0.01, rng.standard_normal(26), 1.0, 2e5, 0.3, {"joint": "arm"})
    again = ActuatorNet.from_dict(net.to_dict())
    u, f = rng.standard_normal(100), rng.standard_normal(100)
    assert np.array_equal(again.predict(u, f), net.predict(u, f))
    assert again.delay_s == pytest.approx(0.04)


def test_validation_chooses_among_the_same_candidates():
    # a noisy known network: both selections refine the same candidates (same
    # seed), so the one chosen on the validation record is never worse there
    rng = np.random.default_rng(5)
    w = 0.6 * rng.standard_normal(N.n_weights(5))
    w[2:15:3] = np.clip(w[2:15:3], -0.5, 0.5)
    truth = ActuatorNet(5, 4, 0.01, w, scale_u=1.5, scale_f=5e4, scale_v=0.2)
    train = [_sequence(truth, s, n=600) for s in (1, 2)]
    for s in train:
        s.velocity = s.velocity + 0.01 * rng.standard_normal(len(s.velocity))
    check = _sequence(truth, 8, n=600)
    plain = fit(train, hidden=5, delays=range(0, 9, 2), starts=2)
    chosen = fit(train, hidden=5, delays=range(0, 9, 2), starts=2, validation=[check])

    def err(net):             # the selection's own measure: free-run squared error
        return np.sum((net.predict(check.command, check.load, check.velocity[0])
                       - check.velocity) ** 2)
    assert err(chosen) <= err(plain) + 1e-12
    assert chosen.info["validation"] == ["s8"] and "rms_validation [m/s]" in chosen.info
