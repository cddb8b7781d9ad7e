"""What each column of the tables the report shows means, with its unit, and why a cell of it can
be NaN: one mapping for the studies' tables (``tiltri.metrics``, docs/metrics.md), the campaign's
``summary.csv`` and the contest's ``leaderboard.csv``. The unit a study's ``.md`` gives a column
comes first; these are for the columns whose ``.md`` gives none. tests/test_report.py checks that
every metric, vehicle, campaign-summary and leaderboard column has an entry here and that each unit
here is the one the ``.md`` files give.
"""

from __future__ import annotations

from ..metrics import RECOVERY_BAND_DEG, RECOVERY_ENVELOPE_S, SETTLING_BAND

__all__ = ["COLUMNS", "NAN_REASONS", "DIVERGED"]

_AXES = ("roll", "pitch", "yaw")

#: column -> (unit, meaning); unit "" for a name or a label, "-" for a number without a unit
COLUMNS: dict[str, tuple[str, str]] = {
    # the keys of a run
    "controller": ("", "the attitude control law"),
    "law": ("", "the attitude control law"),
    "case": ("", "the robustness case of the paper"),
    "airframe": ("", "the rotor-level airframe"),
    "condition": ("", "the fault of the run, from its onset (Table 3: 12 s, Table 5: 8 s; healthy: none)"),
    "plant": ("", "the plant flown: the paper's model or the rotor-level vehicle"),
    "sensing": ("", "the simulated sensors and attitude estimator the law reads (perfect: the true state)"),
    "status": ("", "completed, or diverged: the run stopped before its end (a state became non-finite, or |pitch| "
                        "reached simulation.max_pitch_deg)"),
    # the paper's indices (tiltri.metrics.Metrics)
    "ise_rad2s": ("rad²·s", "ISE, ∫ ‖e1‖² dt, e1 = Z − y_d"),
    "ise_deg2s": ("deg²·s", "ISE, ∫ ‖e1‖² dt, in degrees"),
    "iae": ("rad·s", "IAE, ∫ Σ_i |e1_i| dt"),
    "itae": ("rad·s²", "ITAE, ∫ t Σ_i |e1_i| dt"),
    "energy": ("N²·m²·s", "control energy, ∫ ‖u‖² dt"),
    "chattering": ("N·m/s", "chattering: the total variation of the torque u per second"),
    # what practitioners report beside them
    **{f"ise_{a}_deg2s": ("deg²·s", f"ISE of the {a} axis, ∫ e1_{a}² dt") for a in _AXES},
    **{f"overshoot_{a}_pct": ("%", f"the largest overshoot of the {a} attitude past a new set-point, in % of the "
                                   "step") for a in _AXES},
    "overshoot_max_pct": ("%", "the largest overshoot over every axis"),
    **{f"settling_{a}_s": ("s", f"the longest {SETTLING_BAND * 100:g} % settling time of the {a} attitude after a "
                                "set-point change") for a in _AXES},
    "settling_max_s": ("s", f"the longest {SETTLING_BAND * 100:g} % settling time over every axis"),
    "recovery_s": ("s", "the longest recovery time after a fault onset: until max_i |e1_i| is back within its band "
                        "for good"),
    # the rotor-level vehicle (Table 3, tiltri.metrics.VehicleMetrics)
    "e1_max_after_onset_deg": ("deg", "the largest ‖e1‖ after the fault's onset"),
    "saturated_fraction": ("-", "fraction of the samples at which a rotor speed or tilt was commanded at its limit"),
    "alloc_error_max_n_m": ("N·m", "the largest ‖achieved − demanded torque‖ of the allocator"),
    "altitude_lost_m": ("m", "the largest drop below the initial altitude"),
    "crashed": ("", "True when the run diverged or crashed into the ground, lost more than 2 m of altitude or rolled "
                    "or pitched beyond 60° (never when it landed)"),
    "energy_wh": ("W·h", "energy drawn from the battery (world.battery)"),
    "voltage_min_v": ("V", "the least pack voltage (world.battery)"),
    # the position flight stack (Table 5)
    "allocation": ("", "passive: fault-blind allocation; active: detect, isolate and reconfigure the allocation"),
    "max_position_error_m": ("m", "the largest distance to the mission's position set-point after the fault's onset "
                                  "(horizontal only while landing)"),
    "final_position_error_m": ("m", "the distance to the mission's position set-point at the end of the run"),
    "rms_attitude_error_deg": ("deg", "RMS of ‖e1‖, the attitude's distance from the position loop's reference"),
    "detection_time_s": ("s", "from the fault's onset to the detector's first declaration (negative: a false alarm)"),
    "lost_axes": ("", "the axes the allocator reported it could no longer produce"),
    "navigation": ("", "truth: the stack flies on the plant's true position and velocity; eskf: on the navigation "
                       "filter's estimate from the IMU, GNSS, barometer and magnetometer"),
    "nav_position_error_max_m": ("m", "the largest distance from the navigation filter's position to the true one"),
    "nav_attitude_error_max_deg": ("deg", "the largest |filter's attitude − Z| over the samples and axes"),
    # sensing in the loop (Table 4)
    "ise_law_deg2s": ("deg²·s", "ISE of the error the law received (from the attitude estimate)"),
    "estimate_error_max_deg": ("deg", "the largest |attitude estimate − Z| over the samples and axes"),
    # a campaign's summary.csv
    "runs": ("-", "number of runs"),
    "success_rate": ("-", "fraction of the runs that completed"),
    "ise_p95_deg2s": ("deg²·s", "95th percentile of the ISE over the completed runs"),
    "ise_worst_deg2s": ("deg²·s", "the largest ISE of a completed run"),
    "chattering_median": ("N·m/s", "median chattering over the completed runs"),
    # a contest's leaderboard.csv (tiltri.contest.LEADERBOARD_COLUMNS)
    "gains": ("", "paper (the paper's gains), default (the hand-set gains of a law outside the paper) or tuned "
                  "(tuned at the effort weight w)"),
    "effort_weight": ("-", "w, the weight of the energy in the objective ISE + w · energy (0 for paper and default "
                           "gains)"),
    "failure_rate": ("-", "fraction of the test runs that did not complete"),
    "ise_median_deg2s": ("deg²·s", "median ISE over the completed runs (of a contest: its test runs)"),
    "ise_iqr_deg2s": ("deg²·s", "interquartile range of that ISE"),
    "ise_ci_low_deg2s": ("deg²·s", "lower end of the bootstrap 95 % confidence interval of the median ISE"),
    "ise_ci_high_deg2s": ("deg²·s", "upper end of that interval"),
    "energy_median": ("N²·m²·s", "median control energy over the completed test runs"),
    "energy_iqr": ("N²·m²·s", "interquartile range of that energy"),
    "energy_ci_low": ("N²·m²·s", "lower end of the bootstrap 95 % confidence interval of the median energy"),
    "energy_ci_high": ("N²·m²·s", "upper end of that interval"),
    "chattering_iqr": ("N·m/s", "interquartile range of the chattering"),
    "objective_median": ("-", "median objective over every test run, a failed run counting as the failure value"),
    "win_rate_vs_rastc": ("-", "fraction of the test scenarios on which the objective is below rastc's with the same "
                               "kind of gains (a tie counts half)"),
    "wilcoxon_p_vs_rastc": ("-", "p-value of the two-sided Wilcoxon signed-rank test of those pairs"),
    "pairs_vs_rastc": ("-", "number of test scenarios paired with rastc"),
}

DIVERGED = "the run diverged: every index of a run that did not complete is NaN"

_NO_STEP = "the set-point of that axis never changes (a trajectory command has no set-points)"
_NEVER_SETTLED = (f"after one of its set-point changes from a to b the attitude y is still outside "
                  f"{SETTLING_BAND * 100:g} % of the step, |y − b| > {SETTLING_BAND:g} |b − a|, at the last sample "
                  "before the next change or the end of the run: it never settled")
_NO_COMPLETED = "no run of it completed"

#: column -> why a cell of it is NaN (besides a diverged run, :data:`DIVERGED`)
NAN_REASONS: dict[str, str] = {
    **{f"overshoot_{a}_pct": _NO_STEP for a in _AXES},
    "overshoot_max_pct": "no axis's set-point changes",
    **{f"settling_{a}_s": f"{_NEVER_SETTLED}; or {_NO_STEP}" for a in _AXES},
    "settling_max_s": f"on some axis, {_NEVER_SETTLED}; or no axis's set-point changes",
    "recovery_s": ("no fault onset lies inside the run (no fault, or a fault present from t = 0); or the error "
                   f"max_i |e1_i| is still outside its band (the larger of {RECOVERY_BAND_DEG:g}° and its largest "
                   f"value over the {RECOVERY_ENVELOPE_S:g} s before the onset) at the last sample before the next "
                   "onset or set-point change or the end of the run: it never recovered"),
    **{k: _NO_COMPLETED for k in ("ise_p95_deg2s", "ise_worst_deg2s", "chattering_median")},
    **{k: "the vehicle flew without a battery (world.battery off)" for k in ("energy_wh", "voltage_min_v")},
    "ise_median_deg2s": "no run of it completed (of a contest: no test run)",
    **{k: "no test run of it completed" for k in (
        "ise_iqr_deg2s", "ise_ci_low_deg2s", "ise_ci_high_deg2s", "energy_median", "energy_iqr",
        "energy_ci_low", "energy_ci_high", "chattering_iqr")},
    **{k: "the row is rastc itself (the reference), or rastc has no test run with the same kind of gains"
       for k in ("win_rate_vs_rastc", "wilcoxon_p_vs_rastc")},
}
