"""The UAV's position relative to the helipad, filtered from the station's reports (Sec. VI)."""

from __future__ import annotations

import numpy as np


class RelativeFilter:
    """Kalman filter on the UAV's position relative to the helipad (ENU), per axis.

    The relative velocity is an input (the UAV's own velocity estimate minus the ASV's
    reported velocity); the station's reports are measurements, propagated over their
    link latency by the caller. The model is linear, so the EKF of Sec. VI reduces to
    this filter: predict p += v dt, var += q dt; update with gain var / (var + r).
    """

    def __init__(self, process_std_mps: float = 0.1, meas_std_m: float = 0.03):
        self.q = process_std_mps**2  #: process variance, m^2/s
        self.r = meas_std_m**2  #: measurement variance, m^2
        self.p = np.zeros(3)  #: (3,) estimated UAV-minus-helipad position, m
        self.var = np.full(3, np.inf)  #: (3,) its variance per axis, m^2

    @property
    def initialised(self) -> bool:
        """Whether a report has come in (before it, the estimate means nothing)."""
        return bool(np.all(np.isfinite(self.var)))

    def predict(self, dt: float, rel_velocity: np.ndarray) -> None:
        """Move the estimate by ``rel_velocity`` (3,) m/s over ``dt`` s (not before a report)."""
        if self.initialised:
            self.p = self.p + rel_velocity * dt
            self.var = self.var + self.q * dt

    def update(self, measurement: np.ndarray) -> None:
        """Fuse a relative position (3,) m; the first one initialises the filter."""
        if not self.initialised:
            self.p = measurement.astype(np.float64).copy()
            self.var = np.full(3, self.r)
            return
        gain = self.var / (self.var + self.r)
        self.p = self.p + gain * (measurement - self.p)
        self.var = (1 - gain) * self.var
