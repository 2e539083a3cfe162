"""A constant-velocity Kalman filter on the floor plane, for many tracks at once.

State per track ``x = (px, py, vx, vy)``: position, metres, and velocity,
metres per second, world frame. The motion model is the constant white-noise
acceleration (CWNA) model the paper uses for its particle filters (§3): over
a step ``dt`` the velocity changes by a random acceleration of standard
deviation ``accel_std`` (m/s²), with the discretised process noise
``Q = q * [[dt³/3, dt²/2], [dt²/2, dt]]`` per axis, ``q = accel_std²``.
The measurement is the position, with noise ``meas_std`` (m) per axis.

Written in numpy rather than with ``cv2.KalmanFilter``: OpenCV's filter is
one object per target with float32 matrices; here every track's state is a
row of one (n, 4) array and covariance a slice of one (n, 4, 4) array, so
predicting all tracks is one batched product in float64, and a track is
created, copied or dropped by indexing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mhbench.errors import UserInputError

__all__ = ["ConstantVelocityKalman"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ConstantVelocityKalman:
    """The filter's model; states ``x`` (n, 4) and covariances ``P`` (n, 4, 4) are passed in and out.

    ``dt``: seconds per step; ``accel_std``: m/s²; ``meas_std``: metres;
    ``init_speed_std``: standard deviation of a new track's unknown
    velocity, m/s.
    """

    dt: float
    accel_std: float = 2.0
    meas_std: float = 0.1
    init_speed_std: float = 1.0

    def __post_init__(self) -> None:
        for name in ("dt", "accel_std", "meas_std", "init_speed_std"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise UserInputError(
                    f"Kalman filter: {name} must be a positive number, got {value!r}"
                )

    @property
    def F(self) -> FloatArray:
        """Transition (4, 4): ``p += v dt``."""
        F = np.eye(4)
        F[0, 2] = F[1, 3] = self.dt
        return F

    @property
    def Q(self) -> FloatArray:
        """Process noise (4, 4) of the CWNA model."""
        dt, q = self.dt, self.accel_std**2
        block = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
        Q = np.zeros((4, 4))
        for axis in (0, 1):
            idx = np.ix_([axis, axis + 2], [axis, axis + 2])
            Q[idx] = block
        return Q

    @property
    def H(self) -> FloatArray:
        """Measurement (2, 4): the position."""
        return np.eye(2, 4)

    def initiate(self, z: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """States (n, 4) and covariances (n, 4, 4) of new tracks at measured positions ``z`` (n, 2)."""
        z = np.asarray(z, dtype=np.float64).reshape(-1, 2)
        x = np.hstack([z, np.zeros_like(z)])
        P = np.diag([self.meas_std**2] * 2 + [self.init_speed_std**2] * 2)
        return x, np.repeat(P[None], len(z), axis=0)

    def predict(self, x: FloatArray, P: FloatArray) -> tuple[FloatArray, FloatArray]:
        """One step ahead: ``x F^T`` and ``F P F^T + Q``, batched."""
        F = self.F
        return x @ F.T, F @ P @ F.T + self.Q

    def update(self, x: FloatArray, P: FloatArray, z: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Posterior states and covariances after measuring positions ``z`` (n, 2), batched.

        Joseph form ``(I - K H) P (I - K H)^T + K R K^T``, which keeps ``P``
        symmetric positive definite under rounding.
        """
        z = np.asarray(z, dtype=np.float64).reshape(-1, 2)
        H = self.H
        R = np.eye(2) * self.meas_std**2
        S = H @ P @ H.T + R  # (n, 2, 2)
        K = P @ H.T @ np.linalg.inv(S)  # (n, 4, 2)
        innovation = z - x @ H.T
        x_new = x + np.einsum("nij,nj->ni", K, innovation)
        A = np.eye(4) - K @ H
        P_new = A @ P @ A.transpose(0, 2, 1) + K @ R @ K.transpose(0, 2, 1)
        return x_new, P_new
