"""What the figures show: every law where the text compares laws, readable steady state, named nodes."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pyarrow as pa
import pytest

import tiltri
from tiltri.campaign.figures import campaign_cdf_figure, campaign_min_effectiveness_figure
from tiltri.studies import CASES, bundled_scenario
from tiltri.studies.cases import cases_figure, cases_laws_figure
from tiltri.studies.paper import attitude_figure, torque_figure, weights_figure

LAWS = {"rastc": "RASTC", "rastc_nocuc": "RASTC without CUC", "smc": "SMC"}


@pytest.fixture(scope="module")
def case_scenarios() -> dict[str, tiltri.Scenario]:
    return {case: tiltri.load_scenario(bundled_scenario(case)) for case in CASES}


@pytest.fixture(scope="module")
def case_runs(case_scenarios) -> dict[tuple[str, str], tiltri.Result]:
    return {(case, law): tiltri.simulate(sc, law) for case, sc in case_scenarios.items() for law in LAWS}


@pytest.fixture(scope="module")
def torque_fig(paper_runs):
    fig = torque_figure(paper_runs)
    yield fig
    plt.close(fig)


def lines_by_label(ax) -> dict:
    return {line.get_label(): line for line in ax.get_lines() if not line.get_label().startswith("_")}


def total_variation(line, t0: float, t1: float) -> float:
    t, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
    return float(np.sum(np.abs(np.diff(y[(t >= t0) & (t <= t1)]))))


def assert_inset_clear_of_data(fig, ax, inset):
    """No sample of the panel's curves lies under the inset (display coordinates, after a draw)."""
    fig.canvas.draw()
    box = inset.get_window_extent()
    for line in ax.get_lines():
        pts = ax.transData.transform(np.column_stack([line.get_xdata(), line.get_ydata()]))
        under = (pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1)
        assert not under.any(), f"{line.get_label()} runs under the inset"


def test_torque_figure_draws_every_law_on_every_axis(torque_fig, paper_runs):
    panels = torque_fig.axes
    assert len(panels) == 3
    for i, ax in enumerate(panels):
        lines = lines_by_label(ax)
        assert set(lines) == set(LAWS.values())
        for law, label in LAWS.items():
            np.testing.assert_array_equal(lines[label].get_xdata(), paper_runs[law].t)
            np.testing.assert_array_equal(lines[label].get_ydata(), paper_runs[law].u[:, i])
    legend = [t.get_text() for t in torque_fig.legends[0].get_texts()]
    assert len(legend) == 4 and legend[-1] == "command step, t = 10 s"  # the paper's step, marked on every panel
    for law, label in LAWS.items():
        entry = next(text for text in legend if text.startswith(label + " ("))
        assert f"{paper_runs[law].metrics.chattering:.4g}" in entry


def test_torque_insets_resolve_the_smc_chattering(torque_fig, paper_runs):
    t_end = paper_runs["rastc"].t[-1]
    for i, ax in enumerate(torque_fig.axes):
        (inset,) = ax.child_axes
        t0, t1 = inset.get_xlim()
        assert 0.01 <= t1 - t0 <= 0.1 and 11.0 <= t0 < t1 <= t_end  # a few tens of ms, after the step transient
        lines = lines_by_label(inset)
        assert set(lines) == set(LAWS.values())
        smc, rastc = total_variation(lines["SMC"], t0, t1), total_variation(lines["RASTC"], t0, t1)
        assert smc > 100 * rastc and smc > 10.0  # switching every sample at about the SMC gain J eta = 1..2 N m
        k = (paper_runs["smc"].t >= t0) & (paper_runs["smc"].t <= t1)
        np.testing.assert_array_equal(lines["SMC"].get_ydata(), paper_runs["smc"].u[k, i])
        lo, hi = inset.get_ylim()
        u = paper_runs["smc"].u[k, i]
        assert lo <= u.min() and u.max() <= hi and hi - lo < 1.5 * (u.max() - u.min())
    assert_inset_clear_of_data(torque_fig, torque_fig.axes[0], torque_fig.axes[0].child_axes[0])


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_error_panel_has_a_steady_state_inset(paper_runs, axis):
    fig = attitude_figure(paper_runs, axis)
    try:
        ax_err = fig.axes[1]
        (inset,) = ax_err.child_axes
        assert inset.get_xlim() == pytest.approx((15.0, 20.0))  # second half after the 10 s command step
        main_lo, main_hi = ax_err.get_ylim()
        lo, hi = inset.get_ylim()
        assert hi - lo < 0.1 * (main_hi - main_lo)
        for law, label in LAWS.items():
            res = paper_runs[law]
            k = (res.t >= 15.0) & (res.t <= 20.0)
            e = np.rad2deg(res.e1[k, axis])
            assert lo <= e.min() and e.max() <= hi
            np.testing.assert_array_equal(lines_by_label(inset)[label].get_ydata(), e)
        assert_inset_clear_of_data(fig, ax_err, inset)
    finally:
        plt.close(fig)


def test_case_figures_name_the_parameters_and_zoom_the_error(case_runs, case_scenarios):
    rastc = {case: case_runs[case, "rastc"] for case in CASES}
    fig = cases_figure(rastc, 2, scenarios=case_scenarios)
    try:
        texts = [t.get_text() for t in fig.legends[0].get_texts()]
        for case, sc in case_scenarios.items():
            f = sc.actuator_fault
            (entry,) = [t for t in texts if t.startswith(f"Case {case[-1]}:")]
            assert f"$K_u$ = {f.effectiveness[0]:g}" in entry
            assert rf"$\tau_f$ = {f.bias_torque_n_m[0]:g} N m" in entry
            assert f"{sc.disturbance.amplitude_n_m[0]:g} N m" in entry
            assert rf"$c_\Lambda$ = {sc.uncertainty.coefficient:g}" in entry
        assert "$K_u$ = 0.7" in texts[-2] and texts[-1] == "command step, t = 10 s"  # case 3, then the step
        ax_err = fig.axes[1]
        (inset,) = ax_err.child_axes
        assert np.diff(inset.get_ylim())[0] < 0.3 * np.diff(ax_err.get_ylim())[0]
    finally:
        plt.close(fig)


def test_cases_laws_figure_shows_every_law_in_every_case(case_runs, case_scenarios):
    fig = cases_laws_figure(case_runs, scenarios=case_scenarios)
    try:
        axes = np.array(fig.axes).reshape(3, len(CASES))
        for c, case in enumerate(CASES):
            title = axes[0, c].get_title()
            assert f"$K_u$ = {case_scenarios[case].actuator_fault.effectiveness[0]:g}" in title
            assert f"SMC {case_runs[case, 'smc'].metrics.ise_deg2s:.4g}" in title
            for i in range(3):
                lines = lines_by_label(axes[i, c])
                assert set(lines) == set(LAWS.values())
                for law, label in LAWS.items():
                    np.testing.assert_array_equal(lines[label].get_ydata(), np.rad2deg(case_runs[case, law].e1[:, i]))
        assert "SMC 229.7" in axes[0, 2].get_title()  # Table 2's finding, case 3
        for i in range(3):  # one y-range per row, so the cases compare at a glance
            assert len({a.get_ylim() for a in axes[i]}) == 1
    finally:
        plt.close(fig)


def test_weights_legend_names_exactly_the_active_nodes(paper_runs, paper):
    res = paper_runs["rastc"]
    peak = np.abs(res.Theta_hat).max(axis=(0, 2))
    active = np.flatnonzero(peak > 1e-3 * peak.max())
    assert 0 < len(active) < len(peak)  # some nodes stay ~0 in the paper scenario
    fig = weights_figure(res, centers=paper.control.rbf.centers)
    try:
        texts = [t.get_text() for t in fig.legends[0].get_texts()]
        named = [t for t in texts if t.startswith("node ")]
        assert sorted(int(t.split(",")[0].split()[1]) for t in named) == [j + 1 for j in active]
        for j in active:
            (entry,) = [t for t in named if t.startswith(f"node {j + 1},")]
            assert f"= {paper.control.rbf.centers[j]:g}" in entry
        quiet = len(peak) - len(active)
        assert any(t.startswith(f"{quiet} other nodes") for t in texts)
        assert f"{len(active)} of {len(peak)} nodes active" in fig.axes[0].get_title()
        for i, ax in enumerate(fig.axes):
            lines = [line for line in ax.get_lines() if line.get_gid() != "command step"]
            assert len(lines) == len(peak)
            drawn = {tuple(np.asarray(line.get_ydata())[::997]) for line in lines}
            assert drawn == {tuple(res.Theta_hat[::997, j, i]) for j in range(len(peak))}
    finally:
        plt.close(fig)


def campaign_table():
    rows = [("rastc", "completed", 2e-3, 0.9), ("rastc", "completed", 5e-3, 0.6), ("rastc", "diverged", np.nan, 0.35),
            ("smc", "completed", 3e-3, 0.9), ("smc", "diverged", np.nan, 0.6), ("smc", "diverged", np.nan, 0.35)]
    ctrl, status, ise, kmin = zip(*rows)
    return pa.table({"controller": list(ctrl), "status": list(status), "ise_rad2s": list(ise),
                     "ise_deg2s": [x * (180.0 / np.pi) ** 2 for x in ise], "min_effectiveness": list(kmin)})


def test_campaign_scatter_has_one_panel_per_law_and_a_diverged_band():
    table = campaign_table()
    fig = campaign_min_effectiveness_figure(table)
    try:
        by_label = {ax.get_label(): ax for ax in fig.axes}
        assert set(by_label) == {"ise:rastc", "ise:smc", "diverged:rastc", "diverged:smc"}
        rows = table.to_pylist()
        for law in ("rastc", "smc"):
            ise_ax, band = by_label[f"ise:{law}"], by_label[f"diverged:{law}"]
            done = sorted((r["min_effectiveness"], r["ise_deg2s"]) for r in rows
                          if r["controller"] == law and r["status"] == "completed")
            lost = sorted(r["min_effectiveness"] for r in rows if r["controller"] == law and r["status"] == "diverged")
            on_ise = np.concatenate([c.get_offsets() for c in ise_ax.collections])
            np.testing.assert_allclose(sorted(map(tuple, on_ise)), done)
            on_band = np.concatenate([c.get_offsets() for c in band.collections])
            assert sorted(on_band[:, 0]) == pytest.approx(lost)
            assert ise_ax.get_yscale() == "log" and band.get_yscale() == "linear"
            assert ise_ax.get_shared_x_axes().joined(ise_ax, band)
            assert band.get_position().y0 > ise_ax.get_position().y1  # the band sits above the ISE axes
            assert f"{len(lost)} diverged" in band.get_title()
    finally:
        plt.close(fig)


def test_campaign_cdf_ends_at_each_success_rate():
    fig = campaign_cdf_figure(campaign_table())
    try:
        ax = fig.axes[0]
        lines = lines_by_label(ax)
        assert lines["RASTC (2/3 completed)"].get_ydata()[-1] == pytest.approx(2 / 3)
        assert lines["SMC (1/3 completed)"].get_ydata()[-1] == pytest.approx(1 / 3)
        assert ax.get_ylim()[1] >= 1.0
    finally:
        plt.close(fig)
