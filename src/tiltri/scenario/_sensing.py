"""What the laws measure: the simulated gyro, accelerometer and heading sensor, and the estimator."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from ._types import _Model, table_model


#: [sensors.gyro], [sensors.accel], [sensors.heading]: y = (1 + scale_error) x + b + N sqrt(f_s) n, b walking
#: by K sqrt(T_s) w (tt_sensors.h); every default is the perfect sensor
GyroSensor = table_model("GyroSensor", "sensors.gyro", "The gyro (tt_gyro_params), in degrees.")
AccelSensor = table_model("AccelSensor", "sensors.accel", "The accelerometer (tt_accel_params), specific force, body FRD.")
HeadingSensor = table_model("HeadingSensor", "sensors.heading", "The heading sensor (tt_heading_params), in degrees.")

#: [sensors]: what the laws measure (docs/sensing.md); absent: perfect sensing. Its gyro_cutoff_hz
#: is the gyro low-pass's (tt_lpf_params); preset, name and seed are the scenario's own.
Sensors = table_model(
    "Sensors", "sensors", "What the laws measure (docs/sensing.md). Absent: perfect sensing.",
    first={"preset": (str, ""),  # an IMU class of scenarios/sensors/ (its gyro and accel noise)
           "name": (str, ""),
           "seed": (Annotated[int, Field(ge=0, lt=2**63)], 0)},
    gyro=(GyroSensor, GyroSensor()), accel=(AccelSensor, AccelSensor()), heading=(HeadingSensor, HeadingSensor()),
    order=("preset", "name", "seed", "gyro", "accel", "heading"))


class _EstimatorChecks(_Model):
    @model_validator(mode="after")
    def _gains(self):
        if self.k_i_1_s2 > 0 and not self.k_p_1_s > 0:
            raise ValueError("k_p_1_s must be positive when k_i_1_s2 is")
        return self


#: [estimator]: the Mahony explicit complementary filter on gyro, accelerometer and heading (tt_mahony.h)
Estimator = table_model("Estimator", "estimator", "The Mahony explicit complementary filter (tt_mahony_params).",
                        _EstimatorChecks)
