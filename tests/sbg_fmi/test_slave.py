"""The SBGMesh slave class in Python (no FMU binary): registration, parameter mapping, guards, state codec."""
import math
import shutil

import numpy as np
import pytest
from pythonfmu.enums import Fmi2Status

from fmiglue import state as codec
from fmiglue.slave import Refused
from sbg_fmu import datasets
from sbg_fmi.slave import SBGMesh
from sbg_fmi.variables import VARIABLES


def _slave(resources=None, **values):
    slave = SBGMesh(instance_name="test", resources=resources)
    vr = {v.name: v.value_reference for v in slave.vars.values()}
    for name, value in values.items():
        setter = {str: slave.set_string, int: slave.set_integer, float: slave.set_real}[type(value)]
        setter([vr[name]], [value])
    slave.setup_experiment(0.0)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    return slave, vr


def _errors(slave):
    return [m.msg for m in slave.log_queue if m.status == Fmi2Status.error]


def test_variables_are_registered_in_table_order_with_value_reference_equal_to_position():
    slave = SBGMesh(instance_name="test")
    assert [(v.value_reference, v.name) for v in slave.vars.values()] == list(enumerate(v.name for v in VARIABLES))


def test_only_parameters_the_master_sets_override_the_data_set():
    slave = SBGMesh(instance_name="test")
    assert slave.config().damping_ratio is None and slave.config().half_backlash is None
    slave.set_real([[v.name for v in VARIABLES].index("damping_ratio")], [0.07])
    assert slave.config().damping_ratio == 0.07 and slave.config().half_backlash is None


def test_a_data_set_name_resolves_in_the_instances_own_resources(tmp_path):
    own = tmp_path / "sbg_fmu" / "data" / "paper_tables_gte"
    shutil.copytree(datasets.DATA_ROOT / "paper_tables_gte", own)
    slave = SBGMesh(instance_name="test", resources=str(tmp_path))
    assert slave.config().data_set == str(own)


def test_an_unexpected_exception_in_the_physics_is_refused_not_raised(monkeypatch):
    slave, _ = _slave(stiffness_model="average")

    def boom(_interval, **_options):
        raise RuntimeError("kaboom")

    monkeypatch.setattr(slave._model, "advance", boom)
    assert slave.do_step(0.0, 1e-4) is False
    assert any("unexpected RuntimeError: kaboom" in e for e in _errors(slave))


def test_non_finite_outputs_are_refused_and_the_state_restored(monkeypatch):
    slave, vr = _slave(stiffness_model="average")
    before = slave._model.get_state()
    monkeypatch.setattr(slave._model, "outputs", lambda: {"DTE": math.nan})
    assert slave.do_step(0.0, 1e-4) is False
    assert any("non-finite outputs ['DTE']" in e for e in _errors(slave))
    assert np.array_equal(slave._model.get_state(), before)
    assert math.isfinite(slave.get_real([vr["DTE"]])[0])


def test_state_bytes_round_trip_bit_exactly():
    slave, _ = _slave(stiffness_model="average")
    assert slave.do_step(0.0, 3.3e-4)
    state = slave._get_fmu_state()
    decoded = SBGMesh._fmu_state_from_bytes(SBGMesh._fmu_state_to_bytes(state))
    assert np.array_equal(np.asarray(decoded["model"]["model"]), state["model"]["model"])
    assert decoded["values"] == state["values"] and decoded["time"] == state["time"]
    assert decoded["model"]["last"] == state["model"]["last"] and decoded["explicit"] == state["explicit"]


@pytest.mark.parametrize("data,fragment", [
    (b"garbage", "bad magic"),
    (SBGMesh.STATE_MAGIC + bytes([99]) + b"{}", "format version 99"),
    (SBGMesh.STATE_MAGIC + bytes([codec.VERSION]) + b"{not json", "corrupt"),
    (SBGMesh.STATE_MAGIC + bytes([codec.VERSION]) + b'{"values": {}}', "lacks"),
])
def test_malformed_state_bytes_are_rejected_with_the_reason(data, fragment):
    with pytest.raises(ValueError, match=fragment):
        codec.decode(data, SBGMesh.STATE_MAGIC)
    assert fragment in SBGMesh._fmu_state_from_bytes(data)["invalid"]  # the slave's codec never raises


def test_state_with_a_non_finite_number_is_not_serialized():
    with pytest.raises(ValueError, match="non-finite"):
        codec.encode({"values": {"T_m": math.nan}, "explicit": [], "model": None, "time": 0.0,
                      "initialized": True, "init_error": None}, SBGMesh.STATE_MAGIC)


def test_get_real_returns_every_real_variable_as_its_getter_does_and_refuses_other_types():
    slave, vr = _slave()
    slave.do_step(0.0, 1e-4)
    reals = [v for v in slave.vars.values() if type(v).__name__ == "Real"]
    refs = [v.value_reference for v in reals]
    assert slave.get_real(refs) == [float(v.getter()) for v in reals]
    with pytest.raises(Refused, match=rf"value reference {vr['contact']} \(`contact`\) is a Integer, not a Real"):
        slave.get_real([refs[0], vr["contact"]])


def test_inputs_are_checked_again_after_a_refusal_and_after_a_state_restore():
    """doStep skips re-checking inputs only while they are the ones it last set into the model."""
    slave, vr = _slave(stiffness_model="average")
    n_s, h = slave._v["n_s"], 1e-5
    assert slave.do_step(0.0, h)
    slave.set_real([vr["n_s"]], [1e9])  # past the step budget's speed limit
    assert slave.do_step(h, h) is False and slave.refusal == 2  # Refusal.INPUT
    assert slave.do_step(h, h) is False  # the same bad value is refused again
    slave.set_real([vr["n_s"]], [n_s])
    assert slave.do_step(h, h) and slave._model.inputs["n_s"] == pytest.approx(n_s, rel=1e-15)
    saved = slave._get_fmu_state()
    slave.set_real([vr["n_s"]], [1.5 * n_s])
    assert slave.do_step(2 * h, h) and slave._model.inputs["n_s"] == pytest.approx(1.5 * n_s, rel=1e-15)
    slave._set_fmu_state(saved)  # the model is back at n_s: the master's 1.5 n_s must be set into it again
    slave.set_real([vr["n_s"]], [1.5 * n_s])
    assert slave._model.inputs["n_s"] == pytest.approx(n_s, rel=1e-15)
    assert slave.do_step(2 * h, h) and slave._model.inputs["n_s"] == pytest.approx(1.5 * n_s, rel=1e-15)
