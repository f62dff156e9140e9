"""Meta-tests on the component library (run last: the file name sorts last).

Every registered type is simulated at least once by the suite, its docstring
names every port and parameter, and its kernel is listed in the dispatcher."""
import pytest

from hydrasim.assembly import dispatch
from hydrasim.components import REGISTRY
from tests.conftest import SIMULATED_TYPES


def test_every_registered_type_is_simulated_by_the_suite(request):
    if hasattr(request.config, "workerinput"):
        pytest.skip("a worker of pytest-xdist: the controller checks the workers' union at "
                    "the session's end (tests/conftest.py)")
    if len(SIMULATED_TYPES) < 5:
        pytest.skip("run the whole suite: this test reads what the other tests simulated")
    missing = sorted(set(REGISTRY) - SIMULATED_TYPES)
    assert not missing, f"component types no test simulates: {missing}"


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_docstring_states_ports_parameters_and_equations(name):
    cls = REGISTRY[name]
    doc = cls.__doc__ or ""
    assert len(doc.strip()) > 30, f"{name}: no docstring"
    for p in cls.ports:
        assert p.name in doc, f"{name}: port {p.name!r} not described in the docstring"
    for p in cls.params:
        assert p.name in doc, f"{name}: parameter {p.name!r} not described in the docstring"
    assert "=" in doc, f"{name}: the docstring states no equation"
    for p in cls.params:
        assert p.doc, f"{name}.{p.name}: parameter without a description"


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_kernel_is_dispatched(name):
    assert REGISTRY[name].kernel in dispatch.KERNELS
