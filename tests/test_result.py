"""Result helpers: car bodies of single and articulated vehicles."""

import numpy as np

from vbi3d.solve.result import Result, car_bodies


def test_car_bodies_of_single_and_articulated_units():
    a = np.array([0.0, -0.3, 0.2])
    vehicles = {
        "t.car#1": {"acceleration": {"body.z": a, "body.y": a / 2, "bogie1.z": 10 * a}},
        "t.group#2": {"acceleration": {"body1.z": 2 * a, "body12.pitch": a, "ws3.z": 9 * a}},
    }
    bodies = car_bodies(vehicles)
    assert set(bodies) == {"t.car#1/body", "t.group#2/body1", "t.group#2/body12"}
    assert set(bodies["t.car#1/body"]) == {"z", "y"}
    summary = Result({"bridge": {"sections": {}}, "vehicles": vehicles,
                      "solver": {"iterations": np.ones(3)}}, {}, {}).summary()
    assert summary["vehicles"]["t.car#1/body"] == {"max_abs_body_az_m_s2": 0.3,
                                                   "max_abs_body_ay_m_s2": 0.15}
    assert summary["vehicles"]["t.group#2/body1"]["max_abs_body_az_m_s2"] == 0.6
