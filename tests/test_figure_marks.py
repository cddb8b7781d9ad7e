"""What the figures mark and how they scale: the command steps and fault onsets of every time
plot, RASTC without CUC over RASTC in the torque figures, the tilt limits of Figs 17-19, Fig 20's
airframe columns, Fig 22's linear bars and the campaign's countable diverged runs."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pyarrow as pa
import pytest
from matplotlib.patches import Rectangle

import tiltri
from helpers import ROOT
from tiltri.campaign.figures import campaign_min_effectiveness_figure
from tiltri.studies import CASES, bundled_scenario
from tiltri.studies.cases import cases_laws_figure
from tiltri.studies.paper import attitude_figure, gains_figure, r_zeta_figure, torque_figure, weights_figure
from tiltri.studies.sensing import sensing_indices_figure, sensing_torque_figure, sensing_variant
from tiltri.studies.vehicle import (vehicle_actuators_figure, vehicle_alloc_error_figure, vehicle_errors_figure,
                                    vehicle_variant)

LAWS = ("rastc", "rastc_nocuc", "smc")
CONDITIONS = ("healthy", "tail_rotor_eta0.6", "servo_stuck")


def marks(ax, gid: str) -> list[float]:
    """The x positions of the vertical event lines of that kind on ax."""
    return sorted(float(line.get_xdata()[0]) for line in ax.get_lines() if line.get_gid() == gid)


def legend_texts(fig) -> list[str]:
    return [t.get_text() for leg in fig.legends for t in leg.get_texts()]


@pytest.fixture(scope="module")
def onset_runs():
    """The three laws on fault_onset.toml: a command step at 10 s, faults from 5 s and 12 s."""
    sc = tiltri.load_scenario(ROOT / "scenarios" / "fault_onset.toml")
    return sc, {law: tiltri.simulate(sc, law, record_weights=(law == "rastc")) for law in LAWS}


@pytest.fixture(scope="module")
def vehicle_runs():
    out = {}
    for af in ("tricopter_tail", "tilt_front", "tilt_all"):
        for cond in CONDITIONS:
            sc = vehicle_variant(af, cond)
            for law in LAWS:
                out[af, law, cond] = tiltri.simulate(sc, law)
    return out


def test_every_paper_time_plot_marks_the_command_step_and_the_fault_onsets(onset_runs):
    sc, runs = onset_runs
    steps, onsets = list(sc.command.step_times_s), [ev.time_s for ev in sc.actuator_fault.events]
    assert steps == [10.0] and onsets == [5.0, 12.0]
    figs = [attitude_figure(runs, 0), torque_figure(runs), weights_figure(runs["rastc"]), r_zeta_figure(runs["rastc"]),
            gains_figure(runs["rastc"])]
    try:
        for fig in figs:
            panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>" and ax not in
                      [c for a in fig.axes for c in a.child_axes]]
            assert panels
            for ax in panels:
                assert marks(ax, "command step") == steps
                assert marks(ax, "fault onset") == onsets
            texts = legend_texts(fig) + [t.get_text() for ax in panels if ax.get_legend()
                                         for t in ax.get_legend().get_texts()]
            assert "command step, t = 10 s" in texts and "fault onsets, t = 5, 12 s" in texts
    finally:
        for fig in figs:
            plt.close(fig)


def test_fig13_marks_the_step_and_no_onset_where_the_faults_act_from_the_start():
    scenarios = {case: tiltri.load_scenario(bundled_scenario(case)) for case in CASES}
    runs = {(case, law): tiltri.simulate(sc, law) for case, sc in scenarios.items() for law in LAWS}
    fig = cases_laws_figure(runs, scenarios=scenarios)
    try:
        for ax in fig.axes:
            assert marks(ax, "command step") == [10.0] and marks(ax, "fault onset") == []
        assert "command step, t = 10 s" in legend_texts(fig)
    finally:
        plt.close(fig)


def test_vehicle_time_plots_mark_the_step_everywhere_and_the_onset_in_the_fault_columns(vehicle_runs):
    onset = vehicle_variant("tilt_all", "servo_stuck").fault_onsets
    assert onset == (12.0,)  # Table 3: 2 s after the command step
    for af in ("tricopter_tail", "tilt_front", "tilt_all"):
        for fig in (vehicle_errors_figure(vehicle_runs, af, CONDITIONS),
                    vehicle_actuators_figure(vehicle_runs, af, CONDITIONS)):
            try:
                if fig.subfigs:  # errors: one subfigure per condition
                    cells = [(ax, cond) for sub, cond in zip(fig.subfigs, CONDITIONS) for ax in sub.axes]
                else:  # actuators: one grid, row by row
                    cells = [(ax, CONDITIONS[k % len(CONDITIONS)]) for k, ax in enumerate(fig.axes)]
                assert len(cells) in (6, 9)
                for ax, cond in cells:
                    assert marks(ax, "command step") == [10.0]
                    assert marks(ax, "fault onset") == ([] if cond == "healthy" else [12.0])
            finally:
                plt.close(fig)
    fig = vehicle_alloc_error_figure(vehicle_runs, CONDITIONS)
    try:
        for sub in fig.subfigs:
            for ax, cond in zip(sub.axes, CONDITIONS):
                assert marks(ax, "fault onset") == ([] if cond == "healthy" else [12.0])
                assert marks(ax, "command step") == [10.0]
        assert "fault onset, t = 12 s" in legend_texts(fig)
    finally:
        plt.close(fig)


def test_fig20_has_one_column_per_airframe_titled_with_its_name(vehicle_runs):
    fig = vehicle_alloc_error_figure(vehicle_runs, CONDITIONS)
    try:
        assert [sub._suptitle.get_text() for sub in fig.subfigs] == ["tricopter_tail", "tilt_front", "tilt_all"]
        for sub, af in zip(fig.subfigs, ("tricopter_tail", "tilt_front", "tilt_all")):
            assert len(sub.axes) == len(CONDITIONS)
            for ax, cond in zip(sub.axes, CONDITIONS):
                lines = [line for line in ax.get_lines() if line.get_label() == "RASTC"]
                res = vehicle_runs[af, "rastc", cond]
                np.testing.assert_array_equal(lines[0].get_xdata(), res.t)
    finally:
        plt.close(fig)


@pytest.mark.parametrize("airframe, drawn, named", [("tricopter_tail", [-45.0, 45.0], None),
                                                     ("tilt_front", [-10.0], "90 deg"),
                                                     ("tilt_all", [-45.0, 45.0], None)])
def test_figs_17_to_19_draw_the_tilt_limits_of_the_scenario(vehicle_runs, airframe, drawn, named):
    sc = vehicle_variant(airframe, "healthy")
    servos = [r for r in sc.vehicle.airframe.rotors if any(r.hinge)]
    assert sorted({r.tilt_min_deg for r in servos} | {r.tilt_max_deg for r in servos}) == sorted(
        drawn + ([90.0] if named else []))
    fig = vehicle_actuators_figure(vehicle_runs, airframe, CONDITIONS, scenario=sc)
    try:
        axes = np.array(fig.axes).reshape(2, len(CONDITIONS))
        for ax in axes[1]:
            limits = sorted(float(line.get_ydata()[0]) for line in ax.get_lines() if line.get_gid() == "limit")
            assert limits == drawn
            lo, hi = ax.get_ylim()
            assert lo <= min(drawn) and max(drawn) <= hi
        for ax in axes[0]:
            limits = sorted(float(line.get_ydata()[0]) for line in ax.get_lines() if line.get_gid() == "limit")
            assert limits == [sc.vehicle.airframe.rotor_speed_min_rad_s, sc.vehicle.airframe.rotor_speed_max_rad_s]
        (tilt,) = [t for t in legend_texts(fig) if t.startswith("tilt limits")]
        assert (named in tilt) if named else "above" not in tilt
    finally:
        plt.close(fig)


def _torque_lines(fig):
    for ax in fig.axes:
        if ax in [c for a in fig.axes for c in a.child_axes]:
            continue
        lines = {line.get_label(): line for line in ax.get_lines()}
        yield lines["RASTC"], lines["RASTC without CUC"], ax


def test_torque_figures_draw_rastc_without_cuc_visibly_over_rastc(paper_runs):
    noisy = {law: tiltri.simulate(sensing_variant("paper", "mpu6000"), law) for law in LAWS}
    figs = [torque_figure(paper_runs), sensing_torque_figure(noisy)]
    try:
        for fig in figs:
            for rastc, nocuc, ax in _torque_lines(fig):
                drawn = ax.get_lines()
                on_top = (nocuc.get_zorder(), drawn.index(nocuc)) > (rastc.get_zorder(), drawn.index(rastc))
                assert on_top  # drawn after RASTC and the SMC band, not under them
                assert nocuc.get_zorder() > rastc.get_zorder()
                assert nocuc.get_linewidth() < 0.5 * rastc.get_linewidth()  # RASTC shows on both sides of it
                assert nocuc.get_linestyle() != rastc.get_linestyle() and nocuc.get_linestyle() == "--"
                assert nocuc.get_path_effects()  # a light halo keeps its dashes apart from the blue line
    finally:
        for fig in figs:
            plt.close(fig)


def test_fig22_bars_are_linear_from_zero_and_as_long_as_their_values():
    conds = ("perfect", "mpu6000_delay2_bias_mahony")
    runs = {(p, law, c): tiltri.simulate(sensing_variant(p, c), law) for p in ("paper", "vehicle") for law in LAWS
            for c in conds}
    fig = sensing_indices_figure(runs)
    try:
        axes = np.array(fig.axes).reshape(3, 2)
        deg2 = (180.0 / np.pi) ** 2
        for c, plant in enumerate(("paper", "vehicle")):
            for r, laws in enumerate((("rastc", "rastc_nocuc"), ("smc",), LAWS)):
                ax = axes[r, c]
                assert ax.get_yscale() == "linear" and ax.get_ylim()[0] == 0.0
                bars = [p for p in ax.patches if isinstance(p, Rectangle)]
                assert all(b.get_y() == 0.0 for b in bars)
                want = []
                for law in laws:
                    for cond in conds:
                        res = runs[plant, law, cond]
                        if r < 2:
                            want.append(res.metrics.chattering)
                        else:
                            e = res.Z - res.y_d
                            want.append(float(np.trapezoid(np.einsum("ij,ij->i", e, e), res.t)) * deg2)
                assert sorted(b.get_height() for b in bars) == pytest.approx(sorted(want), rel=1e-12)
        # the vehicle's ISE with the biased estimator (~5400) is cut at the top of a panel that shows ~10
        ise = axes[2, 1]
        assert ise.get_ylim()[1] < 30.0
        cut = [t.get_text() for t in ise.texts if t.get_gid() == "cut"]
        assert len(cut) == 3 and all(float(t.split()[0]) > 1000 for t in cut)
        assert not [t for t in axes[2, 0].texts if t.get_gid() == "cut"]  # the paper plant's are all in view
    finally:
        plt.close(fig)


def test_campaign_diverged_runs_at_one_effectiveness_stay_countable():
    rows = [("rastc", "diverged", 0.5)] * 4 + [("rastc", "diverged", 0.7), ("rastc", "completed", 0.9)]
    ctrl, status, kmin = zip(*rows)
    ise = [np.nan if s == "diverged" else 1e-3 for s in status]
    table = pa.table({"controller": list(ctrl), "status": list(status), "ise_rad2s": ise,
                      "ise_deg2s": [x * (180.0 / np.pi) ** 2 for x in ise], "min_effectiveness": list(kmin)})
    fig = campaign_min_effectiveness_figure(table)
    try:
        band = next(ax for ax in fig.axes if ax.get_label() == "diverged:rastc")
        pts = np.concatenate([c.get_offsets() for c in band.collections])
        at_half = pts[pts[:, 0] == 0.5]
        assert len(at_half) == 4 and len({float(y) for y in at_half[:, 1]}) == 4  # side by side, none hidden
        counts = [t.get_text() for t in band.texts if t.get_gid() == "diverged count"]
        assert counts == ["4"]
        ise_ax = next(ax for ax in fig.axes if ax.get_label() == "ise:rastc")
        np.testing.assert_allclose(ise_ax.collections[0].get_offsets()[:, 1], [1e-3 * (180.0 / np.pi) ** 2])
        assert "deg$^2$" in ise_ax.get_ylabel()
    finally:
        plt.close(fig)
