"""The relative-position filter of the assisted landing (Sec. VI) and the plan's validation."""

import numpy as np
import pytest

from saliency_landing.interfaces.ports import MissionPlan
from saliency_landing.mission.relative_filter import RelativeFilter


def test_filter_tracks_a_moving_offset_from_noisy_reports():
    rng = np.random.default_rng(3)
    f = RelativeFilter(process_std_mps=0.05, meas_std_m=0.03)
    true = np.array([1.0, -0.5, 2.0])
    vel = np.array([-0.2, 0.1, -0.3])  # relative velocity, known as an input
    errors = []
    for k in range(100):
        f.predict(0.1, vel)
        true = true + vel * 0.1
        if k % 3 == 0:  # reports at a third of the control rate, like a lossy link
            f.update(true + rng.normal(0, 0.03, 3))
        errors.append(np.linalg.norm(f.p - true))
    # converged, the estimate beats a single measurement's noise (0.03 sqrt(3) = 0.052)
    assert np.median(errors[20:]) < 0.04


def test_filter_is_uninitialised_until_the_first_report():
    f = RelativeFilter()
    f.predict(0.1, np.ones(3))
    assert not f.initialised
    f.update(np.array([0.1, 0.2, 0.3]))
    assert f.initialised
    np.testing.assert_allclose(f.p, [0.1, 0.2, 0.3])


@pytest.mark.parametrize(
    ("field", "value"), [("task_s", -1.0), ("budget_s", float("nan")), ("cruise_speed_mps", 0.0)]
)
def test_plan_validation_names_the_field(field, value):
    kwargs = dict(
        home_lat_deg=38.0,
        home_lon_deg=-9.0,
        remote_site_enu_m=(10.0, 0.0),
        task_s=1.0,
        budget_s=100.0,
    )
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        MissionPlan(**kwargs)
