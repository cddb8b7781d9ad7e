"""What the laws measure: the simulated gyro, accelerometer and heading sensor, and the estimator."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from .. import _core
from ._types import NonNegative, Real, _Model, _real, _vec3, table_model


_DELAY = Annotated[int, Field(ge=0, le=_core.LIMITS["TT_SENSOR_MAX_DELAY"].value)]
_PERIOD = Annotated[int, Field(ge=1, le=1000)]


class GyroSensor(_Model):
    """The gyro: y = (1 + scale_error) Omega + b + N sqrt(f_s) n, b walking by K sqrt(T_s) w."""

    noise_density_deg_s_sqrthz: NonNegative = 0.0   #: N, as datasheets give it
    bias_deg_s: _vec3(Real) = (0.0, 0.0, 0.0)       #: constant bias b_0
    bias_walk_deg_s2_sqrthz: NonNegative = 0.0      #: K of the bias random walk
    scale_error: _vec3(_real(-1.0, lo_open=True)) = (0.0, 0.0, 0.0)
    period_samples: _PERIOD = 1                     #: sample period, in controller samples
    delay_samples: _DELAY = 0                       #: transport delay, in controller samples


class AccelSensor(_Model):
    """The accelerometer (specific force, body FRD), the same model in m/s^2."""

    noise_density_m_s2_sqrthz: NonNegative = 0.0
    bias_m_s2: _vec3(Real) = (0.0, 0.0, 0.0)
    bias_walk_m_s3_sqrthz: NonNegative = 0.0
    scale_error: _vec3(_real(-1.0, lo_open=True)) = (0.0, 0.0, 0.0)
    period_samples: _PERIOD = 1
    delay_samples: _DELAY = 0


class HeadingSensor(_Model):
    """The heading (yaw) sensor, the same model in degrees, without scale."""

    noise_density_deg_sqrthz: NonNegative = 0.0
    bias_deg: Real = 0.0
    bias_walk_deg_s_sqrthz: NonNegative = 0.0
    period_samples: _PERIOD = 1
    delay_samples: _DELAY = 0


class Sensors(_Model):
    """What the laws measure (docs/sensing.md). Absent: perfect sensing."""

    preset: str = ""              #: an IMU class of scenarios/sensors/ (its gyro and accel noise)
    name: str = ""
    seed: Annotated[int, Field(ge=0, lt=2**63)] = 0
    gyro: GyroSensor = GyroSensor()
    accel: AccelSensor = AccelSensor()
    heading: HeadingSensor = HeadingSensor()
    gyro_cutoff_hz: NonNegative = 0.0  #: second-order Butterworth low-pass of the gyro; 0: none


class _EstimatorChecks(_Model):
    @model_validator(mode="after")
    def _gains(self):
        if self.k_i_1_s2 > 0 and not self.k_p_1_s > 0:
            raise ValueError("k_p_1_s must be positive when k_i_1_s2 is")
        return self


#: [estimator]: the Mahony explicit complementary filter on gyro, accelerometer and heading (tt_mahony.h)
Estimator = table_model("Estimator", "estimator", "The Mahony explicit complementary filter (tt_mahony_params).",
                        _EstimatorChecks)
