"""User laws (docs/user_laws.md): specs that load a law, and the native path that runs a compiled
law inside the C loop: a real numba cfunc and a real shared library built here with the system's cc."""

from __future__ import annotations

import ctypes as C
import json
import os
import pickle
import shutil
import subprocess
import sys
import textwrap

import numba
import numpy as np
import pytest

import tiltri
from tiltri import _core
from tiltri.controllers import (MEAS_LAYOUT, OUTPUT_LAYOUT, REF_LAYOUT, ControllerError, NativeLaw, Status,
                                load_controller, numba_step_signature)

from helpers import PAPER, ROOT, scenario_with

LAWS = ROOT / "examples" / "laws"
PY_SPEC = f"{LAWS / 'smc.py'}:make_smc"
NUMBA_SPEC = f"{LAWS / 'smc_numba.py'}:make_smc"
SIGNALS = ("Z", "Omega", "u", "e1", "e2", "v", "th1_hat", "r")


def build_so(src, out):
    cc = shutil.which("cc") or shutil.which("gcc")
    assert cc, "a C compiler (cc) is needed to build the example law"
    subprocess.run([cc, "-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror",
                    f"-I{ROOT / 'core' / 'include'}", str(src), "-o", str(out), "-lm"], check=True)
    return out


@pytest.fixture(scope="module")
def smc_so(tmp_path_factory):
    """examples/laws/smc.c, built with the line its header gives."""
    return build_so(LAWS / "smc.c", tmp_path_factory.mktemp("so") / "smc_law.so")


@pytest.fixture(scope="module")
def core_smc(paper):
    return tiltri.simulate(paper, "smc")


# ---- the native ABI ------------------------------------------------------------------------

def test_the_packed_layouts_are_the_cores_double_structs():
    """What docs/user_laws.md gives a numba law: meas [Z, Omega, accel, gyro, gyro_filtered], ref [yd, yd_dot, yd_ddot], out
    [u, e1, e2, v, th1_hat, th2_hat, r, theta_norm], each member at the library's own offset / 8."""
    assert MEAS_LAYOUT == {"Z": slice(0, 3), "Omega": slice(3, 6), "accel": slice(6, 9), "gyro": slice(9, 12),
                           "gyro_filtered": slice(12, 15)}
    assert REF_LAYOUT == {"yd": slice(0, 3), "yd_dot": slice(3, 6), "yd_ddot": slice(6, 9)}
    assert OUTPUT_LAYOUT == {"u": slice(0, 3), "e1": slice(3, 6), "e2": slice(6, 9), "v": slice(9, 12),
                             "th1_hat": slice(12, 13), "th2_hat": slice(13, 14), "r": slice(14, 15),
                             "theta_norm": slice(15, 16)}
    lib = _core.load("float64").lib
    tables = _core.load("float64").tables
    members = {(t, m.name): (m.offset, m.size) for t in ("tt_meas", "tt_ref", "tt_output")
               for m in tables[t].members}
    for ctype, layout in (("tt_meas", MEAS_LAYOUT), ("tt_ref", REF_LAYOUT), ("tt_output", OUTPUT_LAYOUT)):
        assert lib.tt_abi_sizeof(ctype.encode()) == 8 * max(sl.stop for sl in layout.values())
        for name, sl in layout.items():
            assert members[(ctype, name)] == (8 * sl.start, 8 * (sl.stop - sl.start)), (ctype, name)
    assert lib.tt_abi_sizeof(b"tt_real") == 8


# ---- the three forms of one law ----------------------------------------------------------------

def test_the_smc_as_python_numba_and_c_flies_the_core_smc_trajectory(paper, core_smc, smc_so):
    """The paper's SMC written three times outside the core follows the core's law to rounding
    over the whole 20 s run (the arithmetic is the same, operation by operation)."""
    for spec in (PY_SPEC, NUMBA_SPEC, f"{smc_so}:smc_step"):
        res = tiltri.simulate(paper, spec)
        assert res.status == "completed" and res.controller == spec and len(res.t) == 20001
        for name in SIGNALS:
            ref = getattr(core_smc, name)
            np.testing.assert_allclose(getattr(res, name), ref, rtol=1e-9, atol=1e-12 * (np.max(np.abs(ref)) or 1.0),
                                       err_msg=f"{spec}: {name}")
        assert res.metrics.ise_deg2s == pytest.approx(core_smc.metrics.ise_deg2s, rel=1e-9)
        assert res.metrics.chattering == pytest.approx(core_smc.metrics.chattering, rel=1e-9)
    assert core_smc.metrics.ise_deg2s == pytest.approx(8.123, abs=5e-4)  # Table 1's SMC row


def test_the_forms_agree_off_the_paper_scenario(smc_so):
    """Another plant and command: a fault from 0.5 s and other gains; the three forms still agree."""
    s = scenario_with(simulation={"duration_s": 2.0}, control={"rate_gain_1_s": [20.0, 20.0, 20.0]},
                      control__smc={"switching_gain_rad_s2": [10.0, 10.0, 10.0]})
    core = tiltri.simulate(s, "smc")
    for spec in (PY_SPEC, NUMBA_SPEC, f"{smc_so}:smc_step"):
        res = tiltri.simulate(s, spec)
        np.testing.assert_allclose(res.u, core.u, rtol=1e-9, atol=1e-12 * np.max(np.abs(core.u)), err_msg=spec)


# ---- native laws: state, telemetry, status ------------------------------------------------------

@numba.cfunc(numba_step_signature())
def _counter(params, state, meas, ref, dt, out):
    """u = -params[0] Omega; th1_hat = how many samples this run has seen (the state)."""
    p, s, m, o = numba.carray(params, 1), numba.carray(state, 1), numba.carray(meas, 6), numba.carray(out, 16)
    for i in range(3):
        o[i] = -p[0] * m[3 + i]
    o[12] = s[0]
    s[0] = s[0] + 1.0
    return 0


@numba.cfunc(numba_step_signature())
def _fails_at_5(params, state, meas, ref, dt, out):
    """Status code params[0] from the sixth sample on."""
    p, s = numba.carray(params, 1), numba.carray(state, 1)
    s[0] = s[0] + 1.0
    return int(p[0]) if s[0] > 5.0 else 0


def test_every_run_starts_from_the_laws_initial_state_and_unset_telemetry_reads_zero():
    s = scenario_with(simulation={"duration_s": 0.1})
    law = NativeLaw(_counter, params=[0.01], state=[0.0])
    first, second = tiltri.simulate(s, law), tiltri.simulate(s, law)
    np.testing.assert_array_equal(first.th1_hat, np.arange(101.0))  # the state advanced once a sample
    np.testing.assert_array_equal(second.th1_hat, first.th1_hat)    # and was reset for the next run
    np.testing.assert_array_equal(second.u, first.u)
    np.testing.assert_array_equal(first.u, -0.01 * first.Omega)
    for name in ("e1", "e2", "v", "th2_hat", "r", "theta_norm"):   # not written by the law: 0
        assert not np.any(getattr(first, name)), name
    assert first.controller == "_counter"
    started = tiltri.simulate(s, NativeLaw(_counter, params=[0.01], state=[40.0], name="from 40"))
    np.testing.assert_array_equal(started.th1_hat, 40.0 + np.arange(101.0))
    assert started.controller == "from 40"


def test_a_native_status_stops_the_run():
    s = scenario_with(simulation={"duration_s": 0.1})
    res = tiltri.simulate(s, NativeLaw(_fails_at_5, params=[float(Status.ERR_SINGULAR)], state=[0.0]))
    assert res.status == "diverged" and res.reason == "attitude at gimbal lock"
    assert len(res.t) == 5 and res.t_stop == pytest.approx(0.005)
    with pytest.raises(RuntimeError, match=r"at t = 0.005 s: _fails_at_5 returned status 42"):
        tiltri.simulate(s, NativeLaw(_fails_at_5, params=[42.0], state=[0.0]))
    with pytest.raises(RuntimeError, match=r"at t = 0.005 s: _fails_at_5 returned invalid parameter"):
        tiltri.simulate(s, NativeLaw(_fails_at_5, params=[float(Status.ERR_PARAM)], state=[0.0]))


def test_a_native_law_runs_in_float64_only(paper, smc_so):
    for spec in (NUMBA_SPEC, f"{smc_so}:smc_step"):
        with pytest.raises(ControllerError, match=r"float64 build only \(tt_real = double\)"):
            tiltri.simulate(paper, spec, precision="float32")
    py = tiltri.simulate(scenario_with(simulation={"duration_s": 0.5}), PY_SPEC, precision="float32")
    assert py.status == "completed"  # a Python law runs through the float32 loop as before


def test_a_library_law_gets_the_outer_params_its_state_and_its_init(smc_so, paper):
    law = NativeLaw.from_library(smc_so, "smc_step")
    assert law.state == bytes(24) and law.params is None and law.init_address is not None
    outer = _core.load().outer(paper)
    assert tuple(outer.J) == tuple(paper.model_inertia) and outer.anti_windup == int(paper.control.anti_windup)
    bad = C.string_at(C.addressof(outer), C.sizeof(outer))
    zero_j = NativeLaw.from_library(smc_so, "smc_step", params=bytes(24) + bad[24:])
    with pytest.raises(ControllerError, match=r"its init refused the run \(returned 2: invalid parameter\)"):
        tiltri.simulate(paper, zero_j)


# ---- specs ------------------------------------------------------------------------------------

LAW_MODULE = '''
import numba
import numpy as np
import tiltri
from tiltri.controllers import NativeLaw, numba_step_signature


class PD:
    def __init__(self, scenario):
        self.J = np.asarray(scenario.model_inertia)

    def init(self):
        return None

    def step(self, state, meas, ref, dt):
        e1 = meas.Z - ref.yd
        return state, tiltri.ControlOutput(u=self.J * (-400.0 * e1 - 40.0 * meas.Omega), e1=e1)


pd_object = PD(tiltri.load_scenario({paper!r}))


@numba.cfunc(numba_step_signature())
def pd_cfunc(params, state, meas, ref, dt, out):
    p, m, r, o = numba.carray(params, 3), numba.carray(meas, 6), numba.carray(ref, 9), numba.carray(out, 16)
    for i in range(3):
        o[3 + i] = m[i] - r[i]
        o[i] = p[i] * (-400.0 * o[3 + i] - 40.0 * m[3 + i])
    return 0


def make_native_pd(scenario):
    return NativeLaw(pd_cfunc, params=scenario.model_inertia)


def not_a_law(scenario):
    return 42
'''


@pytest.fixture(scope="module")
def law_pkg(tmp_path_factory):
    """A folder holding a package ``userpkg`` with a module ``laws``, not on sys.path."""
    root = tmp_path_factory.mktemp("userlaws")
    (root / "userpkg").mkdir()
    (root / "userpkg" / "__init__.py").write_text("")
    (root / "userpkg" / "laws.py").write_text(textwrap.dedent(LAW_MODULE.format(paper=str(PAPER))))
    return root


def test_every_form_of_a_module_spec_loads_the_same_law(law_pkg, paper):
    short = scenario_with(simulation={"duration_s": 1.0})
    runs = {}
    for attr in ("PD", "pd_object", "pd_cfunc", "make_native_pd"):
        for spec in (f"userpkg.laws:{attr}", f"userpkg/laws.py:{attr}"):
            law = load_controller(spec, short, base=law_pkg)
            assert isinstance(law, NativeLaw if "pd_c" in attr or "native" in attr else tiltri.Controller), spec
            runs[spec] = tiltri.simulate(short, law)
    first = runs["userpkg.laws:PD"]
    for spec, res in runs.items():
        np.testing.assert_allclose(res.u, first.u, rtol=1e-12, atol=1e-15, err_msg=spec)
        np.testing.assert_array_equal(res.e1, first.e1)
    # a bare cfunc gets the scenario's tt_outer_params, which start with the model inertia J
    assert np.array_equal(runs["userpkg.laws:pd_cfunc"].u, runs["userpkg.laws:make_native_pd"].u)
    assert load_controller("smc", short) == "smc"
    # a .py file is loaded once per process: the same module, the same compiled function
    a, b = (load_controller(f"{law_pkg}/userpkg/laws.py:make_native_pd", short) for _ in range(2))
    assert a.address == b.address


@pytest.mark.parametrize("spec, why", [
    ("lqr", "unknown controller 'lqr'; choose one of rastc, rastc_nocuc, smc, pid, stsmc, astsmc, indi, geometric, "
            "or a user law: module:attribute, path/to/file.py:attribute or path/to/law.so:symbol"),
    ("nosuchpkg.laws:make", "no module named 'nosuchpkg' on sys.path or in "),
    ("userpkg.laws:nothing", "userpkg.laws has no attribute 'nothing'"),
    ("userpkg/laws.py:not_a_law", "not_a_law(scenario) returned a int, not a controller"),
    ("userpkg.laws:np", "np is a module: neither a controller, a NativeLaw nor a callable"),
    ("userpkg/none.py:x", "no such Python file: "),
    ("my-laws:x", "'my-laws' is neither a module name, a .py file nor a shared library"),
    ("lib/none.so:x", "no such library: "),
])
def test_a_spec_that_does_not_resolve_says_why(law_pkg, paper, spec, why):
    with pytest.raises(ControllerError) as info:
        load_controller(spec, paper, base=law_pkg)
    assert why in info.value.allowed and info.value.value == spec


def test_a_library_without_the_symbol_or_not_a_library(smc_so, tmp_path, paper):
    with pytest.raises(ControllerError, match="exports no symbol 'pd_step'"):
        load_controller(f"{smc_so}:pd_step", paper)
    (tmp_path / "junk.so").write_text("not ELF")
    with pytest.raises(ControllerError, match="the library cannot be loaded"):
        load_controller(f"{tmp_path / 'junk.so'}:x", paper)


# ---- the command line ---------------------------------------------------------------------------

def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "tiltri.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd)


def test_tiltri_run_takes_a_library_and_a_numba_law_and_refuses_a_bad_spec(smc_so, core_smc, tmp_path):
    shutil.copy(smc_so, tmp_path / "law.so")
    for spec, cwd in (("law.so:smc_step", tmp_path), ("examples/laws/smc_numba.py:make_smc", ROOT)):
        proc = cli("run", PAPER, "--controller", spec, "--json", cwd=cwd)
        assert proc.returncode == 0, proc.stderr
        record = json.loads(proc.stdout)
        assert record["status"] == "completed" and record["controller"] == spec
        assert record["metrics"]["ise_rad2s"] == pytest.approx(core_smc.metrics.ise_rad2s, rel=1e-9)
    proc = cli("run", PAPER, "--controller", "law.so:pd_step", "--json", cwd=tmp_path)
    assert proc.returncode == 2
    record = json.loads(proc.stdout)
    assert record["status"] == "error" and record["error"]["file"] is None and record["error"]["field"] is None
    assert record["error"]["message"].startswith("tiltri run: --controller = 'law.so:pd_step': ")
    assert "exports no symbol 'pd_step'" in record["error"]["message"]
    proc = cli("run", PAPER, "--controller", "lqr")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert proc.stderr.startswith("error: tiltri run: --controller = 'lqr': unknown controller 'lqr'; choose one of "
                                  "rastc, rastc_nocuc, smc") and "path/to/law.so:symbol" in proc.stderr


# ---- campaigns ----------------------------------------------------------------------------------

CAMPAIGN = """
name = "userlaws"
base = "short.toml"
controllers = ["smc", "law.so:smc_step", "{numba}", "userpkg.laws:make_native_pd"]
samples = 4
seed = 3
chunk_size = 2

[[parameter]]
path = "actuator_fault.effectiveness"
distribution = "uniform"
low = 0.5
high = 1.0
"""


@pytest.fixture()
def user_campaign(tmp_path, smc_so, law_pkg):
    shutil.copy(smc_so, tmp_path / "law.so")
    shutil.copytree(law_pkg / "userpkg", tmp_path / "userpkg")
    (tmp_path / "short.toml").write_text(f'extends = "{PAPER}"\n[simulation]\nduration_s = 1.0\n')
    path = tmp_path / "campaign.toml"
    path.write_text(CAMPAIGN.format(numba=NUMBA_SPEC))
    return path


def test_a_campaign_runs_user_laws_in_its_workers(user_campaign, tmp_path):
    from tiltri.campaign import load_campaign, read_results, run_campaign

    plan = load_campaign(user_campaign)
    out = run_campaign(plan, tmp_path / "out", workers=2, progress=False)
    rows = read_results(out).to_pylist()
    names = ["smc", "law.so:smc_step", NUMBA_SPEC, "userpkg.laws:make_native_pd"]
    assert [r["controller"] for r in rows] == names * 4 and [r["sample"] for r in rows] == sorted(list(range(4)) * 4)
    for i in range(4):
        mine = {r["controller"]: r for r in rows if r["sample"] == i}
        assert all(r["status"] == "completed" for r in mine.values())
        for spec in names[1:3]:  # the SMC as C and as numba: the core's numbers, sample by sample
            assert mine[spec]["ise_rad2s"] == pytest.approx(mine["smc"]["ise_rad2s"], rel=1e-9)
        assert mine[names[3]]["ise_rad2s"] != mine["smc"]["ise_rad2s"]
    summary = (out / "summary.csv").read_text().splitlines()
    assert [line.split(",")[0] for line in summary[1:]] == names


def test_a_plan_loads_its_laws_by_spec_in_a_fresh_process(user_campaign, tmp_path):
    """What a Dask worker does: unpickle the plan (strings only, no compiled code) and load each
    law by its spec, relative to the campaign file's folder."""
    from tiltri.campaign import load_campaign, run_chunk

    plan = load_campaign(user_campaign)
    blob = tmp_path / "plan.pickle"
    blob.write_bytes(pickle.dumps(plan))
    code = ("import pickle, sys, json; from tiltri.campaign import run_chunk; "
            "plan = pickle.load(open(sys.argv[1], 'rb')); "
            "print(json.dumps([(r['controller'], r['ise_rad2s']) for r in run_chunk(plan, range(1, 2))]))")
    proc = subprocess.run([sys.executable, "-c", code, str(blob)], capture_output=True, text=True, cwd="/")
    assert proc.returncode == 0, proc.stderr
    fresh = json.loads(proc.stdout)
    here = [(r["controller"], r["ise_rad2s"]) for r in run_chunk(plan, range(1, 2))]
    assert fresh == [list(x) for x in here]


def test_a_campaign_refuses_a_user_law_that_does_not_resolve(user_campaign):
    from tiltri.campaign import CampaignError, load_campaign

    user_campaign.write_text(user_campaign.read_text().replace("law.so:smc_step", "law.so:pd_step"))
    with pytest.raises(CampaignError) as info:
        load_campaign(user_campaign)
    err = info.value
    assert err.field == "controllers[1]" and err.value == "law.so:pd_step" and "exports no symbol" in err.allowed
    user_campaign.write_text(user_campaign.read_text().replace('"law.so:pd_step", ', '"lqr", '))
    with pytest.raises(CampaignError, match=r"controllers\[1\] = 'lqr': unknown controller; a user law is written"):
        load_campaign(user_campaign)


def test_a_changed_law_is_a_different_campaign(user_campaign, tmp_path, smc_so):
    """The digest covers each user law's file: results of other code are never resumed."""
    from tiltri.campaign import load_campaign

    before = load_campaign(user_campaign).digest
    assert load_campaign(user_campaign).digest == before
    changed = tmp_path / "law.so.new"  # a new file renamed over the loaded one, whose mapping stays intact
    changed.write_bytes((tmp_path / "law.so").read_bytes() + b"\0")
    os.replace(changed, tmp_path / "law.so")
    assert load_campaign(user_campaign).digest != before


def test_the_numba_recipe_of_the_docs_runs_and_is_the_python_pd(tmp_path, law_pkg):
    """docs/user_laws.md's numba PD, as printed, flies the same run as the same PD in Python."""
    text = (ROOT / "docs" / "user_laws.md").read_text()
    block = next(b for b in text.split("```python")[1:] if "numba_step_signature" in b).split("```")[0]
    (tmp_path / "recipe.py").write_text(block)
    short = scenario_with(simulation={"duration_s": 1.0})
    native = tiltri.simulate(short, f"{tmp_path / 'recipe.py'}:make_pd")
    python = tiltri.simulate(short, load_controller("userpkg.laws:PD", short, base=law_pkg))
    assert native.status == "completed"
    np.testing.assert_allclose(native.u, python.u, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(native.e1, python.e1)


def test_a_native_law_runs_in_the_batch_engine_as_alone(smc_so):
    """A library law in tiltri.run_metrics_batch (each world's own tt_controller, stepped lane by
    lane): the outcome of run_metrics for each world, its indices to 1e-12."""
    law = NativeLaw.from_library(smc_so, "smc_step")
    worlds = [scenario_with(simulation={"duration_s": 3.0}, vehicle={"initial_attitude_deg": [a, -a, 0.0]})
              for a in (-4.0, -1.0, 2.0, 5.0, 8.0)]
    batch = tiltri.run_metrics_batch(worlds, law)
    for s, (m, status, t_stop, reason) in zip(worlds, batch, strict=True):
        want, w_status, w_t_stop, w_reason = tiltri.run_metrics(s, law)
        assert (status, t_stop, reason) == (w_status, w_t_stop, w_reason) == ("completed", 3.0, "")
        for k in ("ise_rad2s", "iae", "energy", "chattering"):
            assert getattr(m, k) == pytest.approx(getattr(want, k), rel=1e-12, abs=0.0), k
        assert m.fault_onsets_s == want.fault_onsets_s
        assert np.isnan(m.overshoot_max_pct) and np.isnan(want.overshoot_max_pct)  # the step at 10 s: after the end
