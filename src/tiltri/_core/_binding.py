"""The binding proper: one loaded library, the structs a scenario fills, and the run of the loop."""

from __future__ import annotations

import ctypes as C
import functools
import keyword
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Callable

import numpy as np

from ..errors import ScenarioError
from ._registry import (Actuation, EnvParams, EnvState, GRAVITY, LAW_INFO, LIMITS, Log, PlantModel, PlantParams, Report,
                        STATUS, Sensing, SimParams, SimPlant, Status, Truth, Types, VehicleParams,
                        _declare_registry, member_of_key, scenario_field_of)
from ._tables import TABLE_INF, Member, _dp, _lib_path, _read_tables

#: a tiltri.scenario.Scenario: the binding reads its fields and never imports the loader, which
#: imports the binding
Scenario = Any


class Core:
    """One loaded core library (double or float controllers)."""

    def __init__(self, path: Path, real: type):
        self.path = path
        self.lib = C.CDLL(str(path))
        self.tables = _read_tables(self.lib)
        self.T = Types(self.tables, real)
        T, lib = self.T, self.lib
        _declare_registry(lib, T.by_c_name)
        sig = {
            "tt_rastc_init": (C.c_int, [C.POINTER(T.RastcParams), C.POINTER(T.RastcState)]),
            "tt_rastc_reset": (None, [C.POINTER(T.RastcParams), C.POINTER(T.RastcState)]),
            "tt_smc_init": (C.c_int, [C.POINTER(T.SmcParams), C.POINTER(T.SmcState)]),
            "tt_smc_reset": (None, [C.POINTER(T.SmcParams), C.POINTER(T.SmcState)]),
            "tt_rastc_step": (C.c_int, [C.POINTER(T.RastcParams), C.POINTER(T.RastcState), C.POINTER(T.Meas),
                                        C.POINTER(T.Ref), real, C.POINTER(T.Output)]),
            "tt_smc_step": (C.c_int, [C.POINTER(T.SmcParams), C.POINTER(T.SmcState), C.POINTER(T.Meas),
                                      C.POINTER(T.Ref), real, C.POINTER(T.Output)]),
            "tt_rbf_phi": (None, [C.POINTER(T.RastcParams), C.POINTER(real), C.POINTER(real)]),
            "tt_sim_run": (C.c_int, [C.POINTER(SimParams), C.POINTER(SimPlant), C.POINTER(C.c_double),
                                     C.POINTER(Sensing), C.POINTER(T.Controller), C.POINTER(Actuation),
                                     C.POINTER(Log), C.POINTER(Report)]),
            "tt_sensing_init": (C.c_int, [C.POINTER(T.SensingParams), C.c_void_p, C.POINTER(Truth),
                                          C.POINTER(C.c_char_p), C.POINTER(C.c_char_p)]),
            "tt_sensing_bind": (None, [C.POINTER(Sensing), C.POINTER(T.SensingParams), C.c_void_p]),
            "tt_plant_deriv": (None, [C.POINTER(PlantParams), C.c_double, C.c_void_p, C.POINTER(C.c_double),
                                      C.POINTER(C.c_double), C.POINTER(C.c_double)]),
            "tt_plant_exogenous": (None, [C.POINTER(PlantParams), C.c_double, C.c_void_p]),
            "tt_vehicle_fcs_init": (C.c_int, [C.POINTER(T.VehicleFcsParams), C.POINTER(T.VehicleFcsState),
                                              C.POINTER(C.c_char_p)]),
            "tt_actuation_vehicle": (None, [C.POINTER(Actuation), C.POINTER(T.VehicleFcsParams), C.POINTER(T.VehicleFcsState)]),
            "tt_vehicle_check": (C.c_int, [C.POINTER(VehicleParams), C.POINTER(C.c_char_p)]),
            "tt_env_obs_size": (C.c_int, [C.POINTER(EnvParams)]),
            "tt_env_action_size": (C.c_int, [C.POINTER(EnvParams)]),
            "tt_env_reset": (C.c_int, [C.POINTER(EnvParams), C.POINTER(EnvState), C.POINTER(C.c_double),
                                       C.POINTER(C.c_double)]),
            "tt_env_step": (C.c_int, [C.c_long, C.c_void_p, C.c_void_p, C.c_void_p, C.c_long, C.c_void_p, C.c_long,
                                      C.c_void_p]),
            "tt_env_work_size": (C.c_ulong, []),
            "tt_env_step_lanes": (C.c_int, [C.c_long, C.c_void_p, C.c_void_p, C.c_void_p, C.c_long, C.c_void_p,
                                            C.c_long, C.c_void_p, C.c_void_p, C.c_ulong]),
            "tt_alloc_init": (C.c_int, [C.POINTER(T.AllocParams), C.POINTER(T.AllocState)]),
            "tt_alloc_step": (C.c_int, [C.POINTER(T.AllocParams), C.POINTER(T.AllocState), C.POINTER(real),
                                        C.POINTER(T.AllocOutput)]),
            "tt_alloc_step6": (C.c_int, [C.POINTER(T.AllocParams), C.POINTER(T.AllocState), C.POINTER(real),
                                         C.POINTER(real), C.POINTER(T.AllocOutput)]),
        }
        for name, (res, args) in sig.items():
            fn = getattr(lib, name)
            fn.restype, fn.argtypes = res, args
        self.plants = {}
        for i in range(lib.tt_plant_count()):
            info = lib.tt_plant(i).contents
            self.plants[info.name.decode()] = PlantModel.from_address(info.model)
        self.laws = {}
        for i in range(lib.tt_law_count()):
            info = lib.tt_law(i).contents
            self.laws[info.name.decode()] = info
        # how to fill each kind of params struct from a scenario: the paper's laws by hand (their
        # keys are spread over the paper's blocks), every other law from its table
        self._fillers: dict[str, Callable[[Scenario], Any]] = {
            "tt_rastc_params": self.rastc_params, "tt_smc_params": self.smc_params}
        for law, entry in LAW_INFO.items():
            if entry.params_type not in self._fillers:
                self._fillers[entry.params_type] = functools.partial(self.table_params, law)

    # ---- filling structs from a scenario -------------------------------------------------
    def outer(self, s: Scenario):
        c = s.control
        return self.T.OuterParams(tuple(s.model_inertia), c.integral_gain_1_s2, c.attitude_gain_1_s, c.rate_gain_1_s,
                            c.torque_limit_n_m or (0.0, 0.0, 0.0), int(c.anti_windup))

    def rastc_params(self, s: Scenario, cuc: bool = True):
        c = s.control
        st, rbf, ds = c.super_twisting, c.rbf, c.dynamic_signal
        p = self.T.RastcParams()
        p.outer = self.outer(s)
        p.ups1, p.ups2, p.kappa, p.eps1 = st.upsilon1, st.upsilon2, st.kappa, st.epsilon1
        p.gamma_th1, p.th1_0 = st.gain_leakage_1_s, st.initial_gain
        p.n_nodes = len(rbf.centers)
        for j, mu in enumerate(rbf.centers):
            p.mu[j] = mu
            for i in range(3):
                p.Theta0[j][i] = rbf.initial_weight
        p.sigma, p.Gamma_Theta, p.lambda_Theta = rbf.width, rbf.learning_rate, rbf.weight_leakage
        p.gamma0, p.r0 = ds.decay_1_s, ds.initial
        p.cuc = int(cuc)
        return p

    def smc_params(self, s: Scenario):
        return self.T.SmcParams(self.outer(s), s.control.smc.switching_gain_rad_s2)

    def table_params(self, law: str, s: Scenario):
        """The params of a law beyond the paper: outer from [control], each keyed member from the
        law's block [control.LAW] (tt_params.h)."""
        p = fill_keyed(self.T.by_c_name[LAW_INFO[law].params_type](), s)
        p.outer = self.outer(s)
        return p

    def fcs_params(self, s: Scenario, force_axes: int | None = None):
        """The vehicle's flight control: thrust command and the allocator's airframe model, and with a
        [mission] or [position_control] section the position flight stack (tt_vehicle_fcs.h)."""
        v, a = s.vehicle, s.vehicle.airframe
        p = self.T.VehicleFcsParams()
        p.thrust = self.T.ThrustParams(s.model_mass, GRAVITY, v.altitude.kp_1_s2, v.altitude.kd_1_s,
                                       v.initial_position_m[2], 0.2)
        set_unkeyed_defaults(p.alloc)  # what the flight stack sets (eta 1, no thrust bounds, ...)
        fill_keyed(p.alloc, s, count=len(a.rotors))  # the allocator's model of the airframe, from its keys
        p.alloc.n_rotors = len(a.rotors)
        p.dt = s.simulation.controller_period_s
        if not s.flight_stack:
            if s.nav_filter:  # attitude flight on the filter's attitude and rate
                self.nav_params(s, p)
            return p
        n = len(a.rotors)
        ft = s.fault_tolerance or s.section_default("fault_tolerance")
        sections = SimpleNamespace(position_control=s.position_control or s.section_default("position_control"),
                                   mission=s.mission or s.section_default("mission"), fault_tolerance=ft,
                                   vehicle=SimpleNamespace(telemetry=v.telemetry or default_of(v, "telemetry")))
        for part in (p.posctl, p.mission, p.fdi, p.telemetry):
            set_unkeyed_defaults(part)
            fill_keyed(part, sections)
        p.stack = 1
        pc, m = p.posctl, sections.mission
        pc.mass, pc.g = s.model_mass, GRAVITY
        pc.thrust_total = n * a.k_f_n_s2 * a.rotor_speed_max_rad_s ** 2
        pc.force_axes = self.force_axes(s) if force_axes is None else force_axes
        p.alloc.force_axes = pc.force_axes
        p.mission.n_legs = len(m.legs)
        for k, leg in enumerate(m.legs):
            p.mission.kind[k] = LEG_KINDS[leg.kind]
        p.mission.home[:] = tuple(v.initial_position_m)
        p.mission.yaw_mode = YAW_MODES[m.yaw_mode]
        p.mission.yaw = np.deg2rad(v.initial_attitude_deg[2] if m.yaw_deg is None else m.yaw_deg)
        fd = p.fdi
        fd.airframe = p.alloc
        fd.airframe.force_axes = 0
        fd.J[:] = tuple(s.model_inertia)
        fd.mass = s.model_mass
        fd.servo_tau = a.servo_time_constant_s
        fd.servo_rate[:] = (np.deg2rad(a.servo_rate_limit_deg_s),) * 3
        p.active = int(ft.allocation == "active")
        p.land_on_lost, p.eta_lost = int(ft.land_on_lost_axis), ft.effectiveness_lost
        if s.nav_filter:
            self.nav_params(s, p)
        return p

    def nav_params(self, s: Scenario, p) -> None:
        """The navigation filter and its sensors (nav = 1): [navigation] into tt_eskf_params, the
        [sensors.gnss], [sensors.baro] and [sensors.mag] sections into the world's sensor models. The
        filter's IMU noise densities the section leaves unset are the IMU's where positive; its sensor
        bias models the section leaves unset are the GNSS wander's and the barometer's (0 included:
        a sensor without one gives an inert state; nav_bias_models); its delay horizon covers the most
        delayed sensor (tt_vehicle_fcs.h)."""
        nav, sens = s.navigation, s.sensors
        p.nav, p.nav_decimation, p.nav_att_tau = 1, nav.decimation_samples, nav.output_attitude_tau_s
        set_unkeyed_defaults(p.eskf)
        fill_keyed(p.eskf, SimpleNamespace(navigation=nav))
        p.eskf.g = GRAVITY
        imu = {"gyro_noise_rad_s_sqrthz": np.deg2rad(sens.gyro.noise_density_deg_s_sqrthz),
               "gyro_bias_rw_rad_s2_sqrthz": np.deg2rad(sens.gyro.bias_walk_deg_s2_sqrthz),
               "accel_noise_m_s2_sqrthz": sens.accel.noise_density_m_s2_sqrthz,
               "accel_bias_rw_m_s3_sqrthz": sens.accel.bias_walk_m_s3_sqrthz}
        for key, value in imu.items():
            if key not in nav.model_fields_set and value > 0:
                setattr(p.eskf, _core_member("navigation." + key), value)
        dt, n = s.simulation.controller_period_s, p.nav_decimation
        blocks = {k: getattr(sens, k) or default_of(sens, k) for k in ("gnss", "baro", "mag")}  # absent: perfect
        for k, part in enumerate((p.gnss, p.baro, p.mag)):
            set_unkeyed_defaults(part)
            fill_keyed(part, SimpleNamespace(sensors=SimpleNamespace(**blocks)))
            part.dt, part.seed = dt, sens.seed
        p.gnss.n_outages = len(blocks["gnss"].outages)
        for key, value in nav_bias_models(p.gnss, p.baro).items():
            if key not in nav.model_fields_set:
                setattr(p.eskf, _core_member("navigation." + key), value)
        p.mag.n_disturbances = len(blocks["mag"].disturbances)
        delays = {"gnss": p.gnss.delay, "baro": p.baro.delay, "mag": p.mag.delay}
        horizon = {kind: (2 * d + n) // (2 * n) for kind, d in delays.items()}  # floor(d / N + 1/2)
        worst = max(horizon, key=horizon.get)
        cap = LIMITS["TT_ESKF_MAX_DELAY"].value
        if horizon[worst] > cap:
            raise ScenarioError(s.source, f"sensors.{worst}.delay_samples", delays[worst],
                                f"is {horizon[worst]} filter samples at navigation.decimation_samples = {n}; the "
                                f"filter's horizon holds at most {cap} (TT_ESKF_MAX_DELAY)")
        p.eskf.delay = horizon[worst]

    def force_axes(self, s: Scenario) -> int:
        """The body horizontal force axes (bit 0 x, bit 1 y) the flight stack asks of the rotor tilts: none
        unless position_control.horizontal is "tilt_rotors", then those the airframe can make apart from its
        torques (the allocator's rank test: what it reports lost with both asked)."""
        pc = s.position_control
        if pc is None or pc.horizontal != "tilt_rotors":
            return 0
        p = self.fcs_params(s, force_axes=0).alloc
        p.force_axes, p.partial = 3, 1
        st, out = self.T.AllocState(), self.T.AllocOutput()
        if self.lib.tt_alloc_init(C.byref(p), C.byref(st)) != Status.OK:
            return 0
        demand = (self.T.real * 6)(p.k_f * p.w_max ** 2, 0, 0, 0, 0, 0)
        self.lib.tt_alloc_step6(C.byref(p), C.byref(st), demand, None, C.byref(out))
        return 3 & ~(out.lost >> 4)

    def setup_actuation(self, s: Scenario, source: str | None = None):
        """(tt_actuation, keep-alive) of a vehicle scenario; None for the paper's plant. The flight
        software's check of the airframe (and the plant's) refuse with a ScenarioError."""
        if s.plant != "vehicle":
            return None
        source = s.source if source is None else source
        p, st, field = self.fcs_params(s), self.T.VehicleFcsState(), C.c_char_p()
        status = self.lib.tt_vehicle_fcs_init(C.byref(p), C.byref(st), C.byref(field))
        if status != Status.OK:
            member = field.value.decode() if field.value else "?"
            axis = member.split(".")[-1]
            why = (f"the airframe cannot produce {'thrust' if axis == 'thrust' else axis + ' torque'}"
                   if axis in ("thrust", "roll", "pitch", "yaw") else f"{member}: {STATUS.get(status, status)}")
            raise ScenarioError(source, "vehicle.airframe", s.vehicle.airframe.name or None,
                                f"refused by the flight software's check: {why}")
        vp = vehicle_params(s)
        if self.lib.tt_vehicle_check(C.byref(vp), C.byref(field)) != Status.OK:
            raise ScenarioError(source, "vehicle.airframe", s.vehicle.airframe.name or None,
                                f"refused by the vehicle's check ({field.value.decode() if field.value else '?'})")
        act = Actuation()
        self.lib.tt_actuation_vehicle(C.byref(act), C.byref(p), C.byref(st))
        act._keep = (p, st)
        return act

    def setup_sensing(self, s: Scenario):
        """(tt_sensing, keep-alive) of a scenario with [sensors] or [estimator]; None: perfect sensing."""
        if s.sensors is None and s.estimator is None:
            return None
        sens, est = s.sensors or s.section_default("sensors"), s.estimator
        dt = s.simulation.controller_period_s
        p = self.T.SensingParams()
        p.sensors.dt = dt
        e = est or s.section_default("estimator")
        fill_keyed(p, SimpleNamespace(sensors=sens, estimator=e))  # the sections its tables key, absent ones at default
        for k, c in enumerate((p.sensors.gyro, p.sensors.accel, p.sensors.heading)):
            c.seed, c.stream = sens.seed, k
        p.lpf.sample_hz = 1.0 / dt
        p.mahony.g = GRAVITY
        p.estimator = int(est is not None)
        state = (C.c_double * ((self.lib.tt_abi_sizeof(b"tt_sensing_state") + 7) // 8))()
        x0 = s.initial_state
        truth = Truth(tuple(x0[0:3]), tuple(x0[3:6]), (0.0, 0.0, 0.0))
        part, field = C.c_char_p(), C.c_char_p()
        status = self.lib.tt_sensing_init(C.byref(p), state, C.byref(truth), C.byref(part), C.byref(field))
        if status != Status.OK:
            where = ".".join(v.value.decode() for v in (part, field) if v.value)
            section = "estimator" if where.startswith("mahony") else "sensors"
            raise ScenarioError(s.source, section, None, f"refused by the core's check ({where}): "
                                f"{STATUS.get(status, status)}")
        sn = Sensing()
        self.lib.tt_sensing_bind(C.byref(sn), C.byref(p), state)
        sn._keep = (p, state)
        return sn

    def setup_law(self, name: str, s: Scenario):
        """Build law ``name`` of the registry for scenario s: (tt_controller, n_weights).

        The struct keeps its params and state alive (``_keep``). A parameter the core's check
        rejects raises ScenarioError naming the scenario field it came from."""
        info = self.laws.get(name)
        if info is None:
            raise ValueError(f"unknown controller {name!r}; the core has {', '.join(self.laws)}")
        params = self._fillers[info.params_type.decode()](s)
        mirror = self.T.by_c_name.get(info.state_type.decode())  # a state without a table is opaque
        state = mirror() if mirror is not None else (C.c_double * ((info.state_size + 7) // 8))()
        ctrl, field = self.T.Controller(), C.c_char_p()
        status = info.setup(C.addressof(params), C.addressof(state), C.addressof(ctrl), C.byref(field))
        if status != Status.OK:
            member = field.value.decode() if field.value else "?"
            path = scenario_field_of(member, s, info.params_type.decode())
            value: Any = s
            for part in path.split("."):
                value = getattr(value, part, None)
            raise ScenarioError(s.source, path, value,
                                f"rejected by the core's {name} check ({member}: {STATUS.get(status, status)}); "
                                f"in {'float32' if self.T.real is C.c_float else 'float64'} it must be finite "
                                "and in its documented range")
        ctrl._keep = (params, state)  # the struct holds raw pointers into these
        return ctrl, ctrl.n_weights


def nav_bias_models(gnss: Any, baro: Any) -> dict[str, float]:
    """The navigation filter's sensor bias models (tt_eskf.h's Gauss-Markov b_p and b_b) from the
    world's GNSS and barometer params, by [navigation] key.

    GNSS: the wander as it is, sigma_h = wander_h, sigma_v = wander_v, tau_p = wander_tau (the same
    process). Barometer: its bias is b_0 + a random walk of density K + a Gauss-Markov drift (std
    drift, time drift_tau), folded into one Gauss-Markov state with tau_b = drift_tau and
    sigma_b^2 = b_0^2 + drift^2 + K^2 drift_tau / 2. That is the drift exactly when b_0 = K = 0; its
    initial variance covers b_0 and the drift's stationary spread (the walk starts at 0: K^2 tau / 2
    more, conservative); its variance rate at the start, 2 sigma_b^2 / tau_b, is the truth's
    2 drift^2 / drift_tau + K^2 plus 2 b_0^2 / tau_b (conservative); a walk is held to K^2 t while
    t << drift_tau, after which the model's variance stops at sigma_b^2 while the walk's grows."""
    var_b = baro.bias ** 2 + baro.drift ** 2 + baro.bias_walk ** 2 * baro.drift_tau / 2
    return {"gnss_wander_h_m": gnss.wander_h, "gnss_wander_v_m": gnss.wander_v, "gnss_wander_tau_s": gnss.wander_tau,
            "baro_bias_std_m": math.sqrt(var_b), "baro_bias_tau_s": baro.drift_tau}


def _core_member(key: str) -> str:
    """The member of tt_eskf_params a navigation key sets."""
    return member_of_key(key).name


def default_of(model: Any, name: str) -> Any:
    """The default of an optional block ``name`` of a scenario model that leaves it None
    (``Scenario.section_default`` for the scenario's own sections)."""
    ann = type(model).model_fields[name].annotation
    return next(a for a in getattr(ann, "__args__", (ann,)) if a is not type(None))()


def scenario_value(s: Any, key: str) -> Any:
    """The value of a scenario key ("disturbance.phase_deg"), None where the scenario has none."""
    for part in key.split("."):
        s = getattr(s, part + "_" if keyword.iskeyword(part) else part, None)
        if s is None:
            return None
    return s


def _in_member_unit(m: Member, v: Any) -> Any:
    return np.deg2rad(v) if m.key_scale != 1.0 else v


def fill_keyed(obj: C.Structure, s: Any, count: int | None = None) -> C.Structure:
    """Set every member of obj that its table keys to its scenario value, converted from the key's
    unit (degrees to radians): a key per item of a list (``rotors[].axis``) sets element i from
    item i, and a plain key of an array member sets its first ``count`` elements (all without
    count). A member that is a struct with a table of its own is filled the same way. Members
    without a value keep theirs."""
    for m in obj._table_.members:
        if not m.param:
            sub = getattr(obj, m.name) if not m.dims else None
            if hasattr(sub, "_table_"):  # a nested block (the sensors' gyro, the vehicle's wind)
                fill_keyed(sub, s, count)
            continue
        if not m.key:
            continue
        if "[]" in m.key:
            items, last = scenario_value(s, m.key.split("[]")[0]), m.key.rsplit(".", 1)[-1]
            for i, item in enumerate(items or ()):
                v = _in_member_unit(m, getattr(item, last))
                row = getattr(obj, m.name)
                if len(m.dims) == 2:
                    row[i][:] = tuple(v)
                else:
                    row[i] = v
            continue
        v = scenario_value(s, m.key)
        if v is None:
            continue
        v = _in_member_unit(m, v)
        if m.items:  # an array of items with a plain key: one value for each
            row = getattr(obj, m.name)
            for i in range(m.dims[0] if count is None else count):
                row[i] = v
        else:
            setattr(obj, m.name, tuple(v) if m.dims else v)
    return obj


def set_unkeyed_defaults(obj: C.Structure) -> C.Structure:
    """Set every parameter of obj that no scenario key sets to its table default (one value for
    every element, or one per element): a cleared structure holds 0, which is not every default
    (the allocator's eta is 1, its thrust bounds -TT_INF and TT_INF)."""
    def value(m: Member, x: float) -> Any:  # the table's TT_INF (1e308, no bound) as infinity: it fits a float
        return int(x) if m.type in ("int", "long", "uint64_t") else math.copysign(math.inf, x) if abs(x) >= TABLE_INF else x

    for m in obj._table_.members:
        if not m.param or m.key or m.required:
            continue
        if not m.dims:
            setattr(obj, m.name, value(m, m.default[0]))
            continue
        row, n1 = getattr(obj, m.name), m.dims[1] if len(m.dims) == 2 else 1
        for i in range(m.dims[0]):
            v = [value(m, m.default[0] if len(m.default) == 1 else m.default[i * n1 + k]) for k in range(n1)]
            if len(m.dims) == 2:
                row[i][:] = tuple(v)
            else:
                row[i] = v[0]
    return obj


def plant_params(s: Scenario) -> PlantParams:
    """The plant struct of a scenario (SI): every keyed member from its key, then the schedule of
    the faults that start in flight."""
    pp = fill_keyed(PlantParams(), s)
    schedule = s.fault_schedule
    pp.n_faults = len(schedule)
    for k, (t, K_u, tau_f) in enumerate(schedule):
        pp.fault_t[k] = t
        pp.fault_K_u[k][:] = K_u
        pp.fault_tau_f[k][:] = tau_f
    return pp


def vehicle_params(s: Scenario) -> VehicleParams:
    """The rotor-level vehicle of a scenario with an airframe (SI): every keyed member from its
    key, the rotor count and gravity, then the schedule of its rotor and servo faults."""
    v = s.vehicle
    vp = fill_keyed(VehicleParams(), s, count=len(v.airframe.rotors))
    # vp.att, a nested block, holds J, d_tau, Lambda and zeta from their keys; K_u = 1, tau_f = 0 and no
    # events (checked at load)
    vp.g, vp.n_rotors = GRAVITY, len(v.airframe.rotors)
    if s.world is not None:  # the wind's gusts (the keyed members, the wind's among them, are filled above)
        vp.wind.n_gusts = len(s.world.wind.gusts)
    schedule = v.fault_schedule
    vp.n_faults = len(schedule)
    for k, (t, eta, mode, value) in enumerate(schedule):
        vp.fault_t[k] = t
        vp.fault_eta[k][:], vp.fault_servo[k][:], vp.fault_servo_value[k][:] = eta, mode, value
    return vp


def sim_params(s: Scenario) -> SimParams:
    sp = SimParams()
    sp.plant_dt = s.simulation.plant_step_s
    sp.substeps = s.simulation.substeps
    sp.n_samples = s.simulation.n_samples
    sp.compute_delay = int(s.simulation.computation_delay)
    sp.theta_max = np.deg2rad(s.simulation.max_pitch_deg)
    sp.command.n_steps = len(s.command.step_times_s)
    for i, t in enumerate(s.command.step_times_s):
        sp.command.t_step[i] = t
    for i, row in enumerate(s.command_values):
        sp.command.value[i][:] = tuple(row)
    sp.command.transition = s.transition_time
    traj = s.trajectory
    if traj is not None:  # the core reads the scenario's arrays in place
        sp.command.n_knots = len(traj.t)
        sp.command.t_knot = traj.t.ctypes.data_as(_dp)
        sp.command.coef = traj.coef.ctypes.data_as(_dp)
        sp._keep = traj
    return sp


@functools.cache
def load(precision: str = "float64") -> Core:
    """The core library for 'float64' or 'float32' controllers (cached)."""
    return Core(_lib_path(precision), C.c_double if precision == "float64" else C.c_float)


LOG_VECTORS = ("Z", "Omega", "y_d", "u", "e1", "e2", "v")
LOG_SCALARS = ("t", "zeta", "th1_hat", "th2_hat", "r", "theta_norm")
#: what the rotor-level vehicle adds to the log, with the columns of each signal
VEHICLE_LOG = {"position": 3, "velocity": 3, "rotor_speed": 3, "tilt": 3, "thrust": 3, "wrench": 4,
               "wind": 3, "airspeed": 1, "battery_voltage": 1, "battery_current": 1, "battery_soc": 1,
               "motor_current": 3, "wrench_cmd": 4, "alloc_error": 4, "saturated": 1}
#: the mission's leg kinds and yaw modes, as tt_mission.h numbers them
LEG_KINDS = {"hold": 0, "waypoint": 1, "velocity": 2, "land": 3}
YAW_MODES = {"hold": 0, "waypoint": 1}
#: what the position flight stack adds
STACK_LOG = {"position_sp": 3, "eta_hat": 3, "fault_flags": 1, "lost": 1, "hover_thrust": 1}
#: what the navigation filter adds (navigation.filter = "eskf")
NAV_LOG = {"nav_position": 3, "nav_velocity": 3, "nav_attitude": 3, "nav_std": 9, "nav_bias": 4, "nav_bias_std": 4,
           "nav_gnss_ratio": 1, "nav_innov": 8, "nav_ratio": 8, "nav_status": 1}
#: what a vehicle with a [world] section adds (the air and the battery)
WORLD_LOG = ("wind", "airspeed", "battery_voltage", "battery_current", "battery_soc", "motor_current")
#: bytes per value in the log (double)
LOG_ITEM_BYTES = 8


def log_columns(n_weights: int = 0) -> int:
    """Columns of the full log table: every signal, plus n_weights logged weights."""
    return 3 * len(LOG_VECTORS) + len(LOG_SCALARS) + n_weights


def run(s: Scenario, make_controller: Callable[[Core], tuple[Any, int]], precision: str = "float64",
        record_weights: bool = False, fields: tuple[str, ...] | None = None):
    """Run the closed loop. make_controller(core) returns (tt_controller struct, n_weights); the
    struct keeps whatever it points to alive (its ``_keep`` attribute).

    Returns (arrays: dict[str, ndarray], report: Report); arrays are cut to the rows written.
    With record_weights, ``arrays["weights"]`` holds the logged NN weights, (rows, n_weights).
    ``fields`` limits the log to those signals (the core skips the others).
    """
    core = load(precision)
    ctrl, n_weights = make_controller(core)
    rows = s.simulation.n_samples + 1
    keep = set(LOG_VECTORS + LOG_SCALARS) if fields is None else set(fields)
    widths = {n: 3 for n in LOG_VECTORS if n in keep}  # columns per signal; scalars have 1
    widths.update({n: 1 for n in LOG_SCALARS if n in keep})
    if record_weights and n_weights:
        widths["weights"] = n_weights
    if s.plant == "vehicle":
        widths.update({n: w for n, w in VEHICLE_LOG.items() if (fields is None or n in fields)
                       and (s.world is not None or n not in WORLD_LOG)})
        if s.flight_stack:
            widths.update({n: w for n, w in STACK_LOG.items() if fields is None or n in fields})
        if s.nav_filter:
            widths.update({n: w for n, w in NAV_LOG.items() if fields is None or n in fields})
    sens = core.setup_sensing(s)
    if sens is not None:
        widths.update({n: 3 for n in ("gyro", "attitude_estimate") if fields is None or n in fields})
    # One row-major table of every signal: the core writes a single memory stream, and the
    # block is large enough to be backed by huge pages. Each signal is a strided view into it.
    block = np.empty((rows, sum(widths.values())))
    base, out, log, col = block.ctypes.data, {}, Log(stride=block.shape[1]), 0
    for n, w in widths.items():
        out[n] = block[:, col] if n in LOG_SCALARS or (w == 1 and n != "weights") else block[:, col:col + w]
        setattr(log, n, C.cast(base + LOG_ITEM_BYTES * col, _dp))
        col += w
    rep = Report()
    model = core.plants[s.plant]
    pp = vehicle_params(s) if s.plant == "vehicle" else plant_params(s)
    act = core.setup_actuation(s)
    work = (C.c_double * ((model.work_size + 7) // 8))()  # 8-byte aligned
    plant = SimPlant(C.addressof(model), C.addressof(pp), C.addressof(work))
    x0 = np.ascontiguousarray(s.initial_state, dtype=float)
    status = core.lib.tt_sim_run(C.byref(sim_params(s)), C.byref(plant), x0.ctypes.data_as(_dp),
                                 None if sens is None else C.byref(sens), C.byref(ctrl),
                                 None if act is None else C.byref(act), C.byref(log), C.byref(rep))
    if status != rep.status:  # e.g. a NULL argument: the report was never filled
        raise RuntimeError(f"tt_sim_run returned {STATUS.get(status, status)!r} but reported "
                           f"{STATUS.get(rep.status, rep.status)!r}")
    return {n: a[: rep.rows] for n, a in out.items()}, rep
