"""The controller FMU as fmpy users see it: validation, the declared interface, open-loop
commands within their bounds, a closed loop with the plant FMU (the ordering of the modes
under a cross current), FMU state, and sampling independent of the communication step."""

import json
import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from conftest import REPO, check_dependencies, co_simulation_variables, start

MEASUREMENTS = ["x_meas", "y_meas", "psi_meas", "u_meas", "v_meas", "r_meas"]
COMMAND = ["tau_x", "tau_y", "tau_n"]
OUTPUTS = COMMAND + ["x_ref", "y_ref", "psi_ref", "dist_x", "dist_y", "dist_n",
                     "damping_a", "damping_b", "current_est_x", "current_est_y"]
# Deliverable set of the four propellers at 1.8 N: |X| + |Y| + |N| / (sqrt(2) * 0.2 m) <= 2 sqrt(2) 1.8 N.
YAW_SCALE = math.sqrt(2.0) * 0.2
THRUST_BOUND = 2.0 * math.sqrt(2.0) * 1.8


def test_validate_fmu_reports_no_problem(controller):
    assert validate_fmu(str(controller.path)) == []


def test_model_structure_declares_the_direct_feedthrough_only(controller):
    # Every output is that of the last sample, except the reference in use: before the
    # first sample it is the external reference as set.
    check_dependencies(controller, {"x_ref": ["x_ref_in"], "y_ref": ["y_ref_in"],
                                    "psi_ref": ["psi_ref_in"]})


def test_model_description_declares_the_interface(controller):
    by_name = co_simulation_variables(controller, "aquafmu_controller")
    for name in MEASUREMENTS + ["x_ref_in", "y_ref_in", "psi_ref_in"]:
        assert by_name[name].causality == "input"
    for name in OUTPUTS + ["qp_status"]:
        assert by_name[name].causality == "output"
    assert by_name["qp_status"].type == "Integer"
    for name in ["mode", "trajectory", "sample_time", "horizon_p", "horizon_c", "eso_bandwidth"]:
        assert by_name[name].causality == "parameter"
    assert float(by_name["sample_time"].start) == 0.1
    assert int(by_name["horizon_p"].start) == 20 and int(by_name["horizon_c"].start) == 5
    assert float(by_name["eso_bandwidth"].start) == 3.0
    assert by_name["tau_n"].unit == "N.m" and by_name["dist_x"].unit == "N"
    # The damping table shipped in resources/ is the IB-LBM characterisation's, with its grid study.
    table = controller.damping_table()
    committed = json.loads((REPO / "results" / "characterize" / "damping_table.json").read_text())
    assert table == committed and len(table["grid_study"]) >= 3


def test_open_loop_command_towards_a_step_reference_respects_the_bounds(controller):
    # Robot held at the origin (measurements stay 0), external reference 1 m ahead in X.
    result = simulate_fmu(str(controller.path), stop_time=5.0, output_interval=0.1,
                          start_values={"trajectory": 0, "mode": 0, "x_ref_in": 1.0},
                          output=COMMAND + ["x_ref", "qp_status"])
    tau = np.stack([result[n] for n in COMMAND], axis=1)
    assert np.all(result["qp_status"][1:] == 0)
    assert result["qp_status"][0] == -1  # before the first sample
    assert np.all(result["x_ref"][1:] == 1.0)
    norm = np.abs(tau[:, 0]) + np.abs(tau[:, 1]) + np.abs(tau[:, 2]) / YAW_SCALE
    assert np.all(norm <= THRUST_BOUND)
    increments = np.abs(np.diff(tau, axis=0))
    assert np.all(increments[:, :2] <= 1.0) and np.all(increments[:, 2] <= YAW_SCALE)
    # It pushes towards the reference: the first sample raises X by at most 1 N, then X saturates.
    assert 0.0 < tau[1, 0] <= 1.0
    assert tau[-1, 0] == pytest.approx(THRUST_BOUND, rel=1e-6)


def coupling(controller, plant):
    """One Gauss-Seidel step of the loop (controller first, as the bundled master) and the
    value references of the reference and the true position."""
    cv = [controller.vr[n] for n in MEASUREMENTS]
    pv = [plant.vr[n] for n in MEASUREMENTS]
    tau_c = [controller.vr[n] for n in COMMAND]
    tau_p = [plant.vr[n] for n in COMMAND]

    def exchange(c, p, t, h):
        c.setReal(cv, p.getReal(pv))
        c.doStep(t, h)
        p.setReal(tau_p, c.getReal(tau_c))
        p.doStep(t, h)

    ref = [controller.vr["x_ref"], controller.vr["y_ref"]]
    truth = [plant.vr["x"], plant.vr["y"]]
    return exchange, ref, truth


def closed_loop(controller, plant, open_slave, mode, seconds=50.0):
    """line02 (0.2 m/s current along Y), Gauss-Seidel as the bundled master: controller first."""
    c = open_slave(controller, f"controller{mode}")
    p = open_slave(plant, f"plant{mode}")
    start(c, controller, integers={"mode": mode, "trajectory": 2})
    start(p, plant, reals={"current_y": 0.2})
    exchange, ref, truth = coupling(controller, plant)
    errors, t, h = [], 0.0, 0.1
    for k in range(int(round(seconds / h))):
        t = k * h
        exchange(c, p, t, h)
        # Both at t + h: x_ref is the reference at the communication point.
        errors.append(np.abs(np.array(p.getReal(truth)) - np.array(c.getReal(ref))))
    return np.mean(errors, axis=0), c


def test_closed_loop_ampc_eso_beats_mpc_on_the_line_against_a_cross_current(controller, plant, open_slave):
    mpc, _ = closed_loop(controller, plant, open_slave, 0)
    ampc_eso, c = closed_loop(controller, plant, open_slave, 3)
    # Same numbers as the Rust closed loop without noise: mpc 0.007/0.030 m, ampc_eso < 1 mm.
    assert ampc_eso[1] < 0.1 * mpc[1], (mpc, ampc_eso)
    assert ampc_eso[0] < mpc[0], (mpc, ampc_eso)
    assert np.all(ampc_eso < 0.005)
    est = c.getReal([controller.vr["current_est_x"], controller.vr["current_est_y"]])
    assert est[0] == pytest.approx(0.0, abs=0.01) and est[1] == pytest.approx(0.2, abs=0.01)


def run(slave, fmu, t, steps, h, drift=0.01):
    rows = []
    for _ in range(steps):
        slave.setReal([fmu.vr["x_meas"], fmu.vr["u_meas"]], [-3.0 + drift * t, drift])
        slave.doStep(t, h)
        t += h
        rows.append(slave.getReal([fmu.vr[n] for n in OUTPUTS]))
    return rows, t


def test_get_and_set_fmu_state_continue_identically(controller, open_slave):
    slave = open_slave(controller, "original")
    start(slave, controller, integers={"trajectory": 1, "mode": 3})
    _, t = run(slave, controller, 0.0, 30, 0.1)
    state = slave.getFMUstate()
    reference, _ = run(slave, controller, t, 20, 0.1)
    slave.setFMUstate(state)
    again, _ = run(slave, controller, t, 20, 0.1)
    assert again == reference
    serialized = slave.serializeFMUstate(state)
    slave.freeFMUstate(state)
    other = open_slave(controller, "restored")
    start(other, controller)
    restored = other.deSerializeFMUstate(serialized)
    other.setFMUstate(restored)
    other.freeFMUstate(restored)
    continued, _ = run(other, controller, t, 20, 0.1)
    assert continued == reference


def test_samples_fall_on_multiples_of_the_sample_time(controller, open_slave):
    def commands(h, until=1.0):
        s = open_slave(controller, f"h{h}")
        start(s, controller, reals={"x_meas": 0.3, "y_meas": -0.2}, integers={"trajectory": 0})
        out, t = {}, 0.0
        for k in range(int(round(until / h))):
            s.doStep(k * h, h)
            out[round((k + 1) * h, 9)] = s.getReal([controller.vr[n] for n in COMMAND])
        return out

    coarse = commands(0.1)
    fine = commands(0.025)
    for t, tau in coarse.items():
        assert fine[t] == tau
    # Between samples the command is held.
    assert fine[0.125] == fine[0.15] == fine[0.175] == fine[0.2] != fine[0.225]


@pytest.mark.parametrize("mode", [0, 1, 2, 3])
def test_a_start_far_from_the_rectangle_reaches_it_without_spinning(controller, plant, open_slave, mode):
    """The robot at rest at the origin, 4.2 m from the rectangle's start (-3, -3), in a current
    (-0.1, 0.15) m/s: it approaches without spinning and then tracks."""
    c = open_slave(controller, f"far{mode}")
    p = open_slave(plant, f"farplant{mode}")
    start(c, controller, integers={"mode": mode, "trajectory": 1})
    start(p, plant, reals={"current_x": -0.1, "current_y": 0.15})
    exchange, ref, truth = coupling(controller, plant)
    yaw_rate = [plant.vr["r"]]
    h, rates, tail = 0.1, [], []
    for k in range(1200):
        t = k * h
        exchange(c, p, t, h)
        rates.append(abs(p.getReal(yaw_rate)[0]))
        if t >= 90.0:
            tail.append(np.linalg.norm(np.array(p.getReal(truth)) - np.array(c.getReal(ref))))
    # Without the reference governor the yaw rate reached 4-5 rad/s and the robot never arrived.
    assert max(rates) < 2.0
    # Plain MPC and MPC+adaptation keep the current's offset; the compensating modes track.
    assert max(tail) < (0.04 if mode in (1, 3) else 0.12), max(tail)
