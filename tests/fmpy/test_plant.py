"""The plant FMU as fmpy users see it: validation, physics against analytic values, FMU state,
independent instances, variable step sizes, and refused calls."""

import ctypes
import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import check_dependencies, co_simulation_variables, start

FMI2_ERROR = 3

OUTPUTS = [
    "x", "y", "psi", "u", "v", "r",
    "x_meas", "y_meas", "psi_meas", "u_meas", "v_meas", "r_meas",
    "f_hydro_x", "f_hydro_y", "m_hydro_n",
    "tau_applied_x", "tau_applied_y", "tau_applied_n",
]


def terminal_speed(a, b, force):
    """Positive root of a*u + b*u^2 = force."""
    return (-a + math.sqrt(a * a + 4.0 * b * force)) / (2.0 * b)


def still_water_fit(plant):
    fit = plant.damping_table()["surge"][0]
    assert fit["cross_speed"] == 0.0
    return fit["a"], fit["b"]


def outputs(slave, plant):
    return slave.getReal([plant.vr[n] for n in OUTPUTS])


def run(slave, plant, t, steps, h):
    """`steps` steps of size h from t; returns the outputs after each step and the end time."""
    rows = []
    for _ in range(steps):
        slave.doStep(t, h)
        t += h
        rows.append(outputs(slave, plant))
    return rows, t


def test_validate_fmu_reports_no_problem(plant):
    assert validate_fmu(str(plant.path)) == []


def test_model_structure_declares_the_direct_feedthrough_only(plant):
    # The state and its measurement are those after the last step; the hydrodynamic force
    # follows the current and the delivered thrust the command at once.
    current = ["current_x", "current_y"]
    command = ["tau_x", "tau_y", "tau_n"]
    expected = {name: current for name in ["f_hydro_x", "f_hydro_y", "m_hydro_n"]}
    expected.update({name: command for name in ["tau_applied_x", "tau_applied_y", "tau_applied_n",
                                                "thrust_1", "thrust_2", "thrust_3", "thrust_4"]})
    check_dependencies(plant, expected)


def test_model_description_declares_the_interface(plant):
    by_name = co_simulation_variables(plant, "aquafmu_plant")
    for name in ["tau_x", "tau_y", "tau_n", "current_x", "current_y"]:
        assert by_name[name].causality == "input"
    for name in OUTPUTS:
        assert by_name[name].causality == "output"
    for name in ["fidelity", "mass", "x0", "y0", "psi0", "thrust_max", "noise_pos_std",
                 "noise_psi_std", "noise_vel_std", "seed", "lbm_dx"]:
        assert by_name[name].causality == "parameter"
    assert float(by_name["mass"].start) == 6.7
    assert float(by_name["thrust_max"].start) == 1.8
    assert by_name["f_hydro_x"].unit == "N" and by_name["m_hydro_n"].unit == "N.m"


@pytest.mark.parametrize("thrust", [0.37, 0.91, 1.36, 1.91])
def test_constant_surge_thrust_reaches_the_terminal_velocity(plant, thrust):
    a, b = still_water_fit(plant)
    signal = np.array([(0.0, thrust), (40.0, thrust)], dtype=[("time", np.double), ("tau_x", np.double)])
    result = simulate_fmu(str(plant.path), stop_time=40.0, output_interval=0.1, input=signal,
                          output=["u", "v", "x", "tau_applied_x", "f_hydro_x"])
    expected = terminal_speed(a, b, thrust)
    u = result["u"][-1]
    assert abs(u - expected) / expected < 0.01, (u, expected)
    # The propellers deliver the command (within the limits) and the damping balances it.
    assert result["tau_applied_x"][-1] == pytest.approx(thrust, rel=1e-12)
    assert result["f_hydro_x"][-1] == pytest.approx(-thrust, rel=1e-3)
    assert abs(result["v"][-1]) < 1e-12


def test_thrust_beyond_the_propeller_limit_is_scaled(plant):
    a, b = still_water_fit(plant)
    result = simulate_fmu(str(plant.path), stop_time=30.0, output_interval=0.1,
                          start_values={"tau_x": 10.0, "thrust_max": 1.8},
                          output=["u", "tau_applied_x", "tau_applied_y"])
    delivered = 2.0 * math.sqrt(2.0) * 1.8  # four propellers at +-45 deg, 1.8 N each
    assert result["tau_applied_x"][-1] == pytest.approx(delivered, rel=1e-12)
    assert abs(result["tau_applied_y"][-1]) < 1e-12
    assert result["u"][-1] == pytest.approx(terminal_speed(a, b, delivered), rel=1e-3)


def test_a_current_pushes_the_robot_downstream_at_its_speed(plant):
    current = np.array([0.1, 0.2])
    result = simulate_fmu(str(plant.path), stop_time=600.0, output_interval=0.5,
                          start_values={"current_x": current[0], "current_y": current[1], "psi0": 0.5},
                          output=["x", "y", "psi", "u", "v", "f_hydro_x", "f_hydro_y"])
    t = result["time"]
    late = t >= 500.0
    drift = np.array([np.polyfit(t[late], result[k][late], 1)[0] for k in ("x", "y")])
    assert np.linalg.norm(drift - current) < 0.01 * np.linalg.norm(current), drift
    # The body-frame velocity turned into the inertial frame is the current as well.
    psi, u, v = result["psi"][-1], result["u"][-1], result["v"][-1]
    inertial = np.array([u * math.cos(psi) - v * math.sin(psi), u * math.sin(psi) + v * math.cos(psi)])
    assert np.linalg.norm(inertial - current) < 0.01 * np.linalg.norm(current)
    assert psi == 0.5
    # The robot started at rest at the origin and travelled downstream, along the current.
    along_unit = current / np.linalg.norm(current)
    travelled = np.array([result["x"][-1], result["y"][-1]])
    along = np.dot(travelled, along_unit)
    assert along > 0.95 * 600.0 * np.linalg.norm(current)
    across = along_unit[0] * travelled[1] - along_unit[1] * travelled[0]
    assert abs(across) < 0.01 * along


def test_get_and_set_fmu_state_continue_identically(plant, open_plant):
    params = {"noise_pos_std": 0.02, "noise_psi_std": 0.01, "noise_vel_std": 0.005,
              "tau_x": 1.5, "tau_n": 0.05, "current_y": 0.2}
    slave = open_plant("original")
    start(slave, plant, params, {"seed": 3})
    _, t = run(slave, plant, 0.0, 50, 0.1)
    state = slave.getFMUstate()
    reference, t_end = run(slave, plant, t, 30, 0.1)
    slave.setFMUstate(state)
    again, _ = run(slave, plant, t, 30, 0.1)
    assert again == reference  # bit-identical, noise included
    # Through bytes into a second instance, as a master restoring a checkpoint would.
    serialized = slave.serializeFMUstate(state)
    slave.freeFMUstate(state)
    assert isinstance(serialized, bytes) and len(serialized) > 0
    other = open_plant("restored")
    start(other, plant)
    restored = other.deSerializeFMUstate(serialized)
    other.setFMUstate(restored)
    other.freeFMUstate(restored)
    assert other.getReal([plant.vr["noise_pos_std"]]) == [0.02]
    continued, _ = run(other, plant, t, 30, 0.1)
    assert continued == reference
    # The noise really is on: restoring replays the same draws, not zero noise.
    assert reference[0][6] != reference[0][0]


def test_two_instances_stay_independent(plant, open_plant):
    setups = {
        "a": ({"tau_x": 1.0, "noise_pos_std": 0.02}, {"seed": 1}),
        "b": ({"tau_y": -0.8, "x0": 2.0, "current_x": 0.1}, {"seed": 2}),
    }

    def alone(key):
        s = open_plant(f"alone_{key}")
        start(s, plant, *setups[key])
        rows, _ = run(s, plant, 0.0, 40, 0.1)
        return rows

    expected = {key: alone(key) for key in setups}
    together = {key: open_plant(f"together_{key}") for key in setups}
    for key, s in together.items():
        start(s, plant, *setups[key])
    rows = {key: [] for key in setups}
    t = 0.0
    for _ in range(40):
        for key, s in together.items():
            s.doStep(t, 0.1)
            rows[key].append(outputs(s, plant))
        t += 0.1
    assert rows == expected
    assert rows["a"] != rows["b"]


def test_variable_communication_steps_match_constant_steps(plant, open_plant):
    params = {"tau_x": 1.2, "tau_y": 0.4, "tau_n": 0.03, "current_x": -0.1}
    even = open_plant("even")
    start(even, plant, params)
    run(even, plant, 0.0, 30, 0.1)
    uneven = open_plant("uneven")
    start(uneven, plant, params)
    t = 0.0
    for h in [0.0123, 0.5, 0.009999999999999998, 0.4777, 1.3, 0.7]:
        uneven.doStep(t, h)
        t += h
    assert t == pytest.approx(3.0, abs=1e-12)
    a = np.array(even.getReal([plant.vr[n] for n in ["x", "y", "psi", "u", "v", "r"]]))
    b = np.array(uneven.getReal([plant.vr[n] for n in ["x", "y", "psi", "u", "v", "r"]]))
    assert np.max(np.abs(a - b)) < 1e-9


def assert_refused(slave, call):
    """`call` fails with fmi2Error, a message is logged, and the instance can still be reset."""
    before = len(slave.messages)
    with pytest.raises(FMICallException) as info:
        call()
    assert f"status {FMI2_ERROR}" in str(info.value)
    new = slave.messages[before:]
    assert any(status == FMI2_ERROR and message for status, _, message in new), new
    slave.reset()
    return " ".join(message for _, _, message in new)


def test_do_step_before_initialisation_is_an_error(plant, open_plant):
    slave = open_plant()
    slave.setupExperiment(startTime=0.0)
    text = assert_refused(slave, lambda: slave.doStep(0.0, 0.1))
    assert "fmi2DoStep" in text


def test_unknown_value_reference_is_an_error(plant, open_plant):
    slave = open_plant()
    start(slave, plant)
    text = assert_refused(slave, lambda: slave.getReal([99999]))
    assert "99999" in text
    start(slave, plant)
    assert_refused(slave, lambda: slave.setReal([99999], [1.0]))


def test_null_array_pointer_is_an_error(plant, open_plant):
    slave = open_plant()
    start(slave, plant)
    vr = (ctypes.c_uint * 1)(plant.vr["x"])
    values = (ctypes.c_double * 1)()
    text = assert_refused(slave, lambda: slave.fmi2GetReal(slave.component, vr, 1, None))
    assert "NULL" in text
    start(slave, plant)
    assert_refused(slave, lambda: slave.fmi2GetReal(slave.component, None, 1, values))
    start(slave, plant)
    assert_refused(slave, lambda: slave.fmi2SetReal(slave.component, vr, 1, None))
    # A null array of length zero is an empty array, not an error.
    start(slave, plant)
    slave.fmi2GetReal(slave.component, None, 0, None)


def test_nan_input_is_an_error(plant, open_plant):
    slave = open_plant()
    start(slave, plant)
    text = assert_refused(slave, lambda: slave.setReal([plant.vr["tau_x"]], [float("nan")]))
    assert "tau_x" in text and "finite" in text
    start(slave, plant)
    assert_refused(slave, lambda: slave.setReal([plant.vr["current_y"]], [float("inf")]))


def test_setting_a_parameter_after_initialisation_is_an_error(plant, open_plant):
    slave = open_plant()
    start(slave, plant)
    slave.doStep(0.0, 0.1)
    text = assert_refused(slave, lambda: slave.setReal([plant.vr["mass"]], [7.0]))
    assert "mass" in text
    # The instance was reset by assert_refused: the parameter is settable again before init.
    start(slave, plant, {"mass": 7.0})
    assert slave.getReal([plant.vr["mass"]]) == [7.0]


def test_invalid_parameter_values_are_errors(plant, open_plant):
    slave = open_plant()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    text = assert_refused(slave, lambda: slave.setReal([plant.vr["mass"]], [-1.0]))
    assert "mass" in text


def test_unknown_fidelity_is_refused_with_a_clear_message(plant, open_plant):
    slave = open_plant()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    text = assert_refused(slave, lambda: slave.setInteger([plant.vr["fidelity"]], [2]))
    assert "fidelity" in text
