"""tiltri report: the manifests and series the studies write, the page built from them, and the
page in a real headless Chromium (Debian's chromium and chromium-driver, driven by Selenium):
no console error, every figure drawn, no request leaving the file."""

from __future__ import annotations

import base64
import csv
import hashlib
import io
import json
import os
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

import tiltri
from tiltri import studies
from tiltri.cli import main
from tiltri.export import read_result
from tiltri.report import MAX_POINTS, build_report, decimate, find_outputs

from helpers import PAPER

CHROMIUM, CHROMEDRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def outputs(report_outputs):
    """Short runs of every kind of output under one folder, as ``make paper`` leaves out/
    (conftest.report_outputs, started at collection in a process of its own)."""
    return report_outputs


# --- what the studies write ----------------------------------------------------------------------------

STUDIES = ("paper", "cases", "vehicle", "sensing")


@pytest.mark.parametrize("name", STUDIES)
def test_manifest_hashes_match_the_files(outputs, name):
    folder = outputs["root"] / name
    m = json.loads((folder / "manifest.json").read_text())
    assert m["study"] == name and m["tiltri"] == tiltri.__version__
    entries = [t[k] for t in m["tables"] for k in ("csv", "md")] + m["figures"] + [r["series"] for r in m["runs"]]
    assert len(m["figures"]) >= 2 and all("series" in r for r in m["runs"])
    for e in entries:
        assert _sha256(folder / e["path"]) == e["sha256"], e["path"]
    for e in m["inputs"]:
        assert _sha256(Path(e["path"])) == e["sha256"], e["path"]
    written = {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()} - {"manifest.json"}
    assert written == {e["path"] for e in entries}, "the manifest lists every file the study wrote"


def test_manifest_inputs_follow_extends_and_presets(outputs):
    paper = json.loads((outputs["root"] / "paper" / "manifest.json").read_text())
    assert {e["path"] for e in paper["inputs"]} == {str(outputs["short"].resolve()), str(PAPER.resolve())}
    assert paper["scenarios"][next(iter(paper["scenarios"]))]["simulation"]["duration_s"] == 12.0
    vehicle = json.loads((outputs["root"] / "vehicle" / "manifest.json").read_text())
    names = {Path(e["path"]).name for e in vehicle["inputs"]}
    assert {"vehicle_paper.toml", "tilt_all.toml"} <= names, names  # the airframe preset is an input too
    sensing = json.loads((outputs["root"] / "sensing" / "manifest.json").read_text())
    assert "mpu6000.toml" in {Path(e["path"]).name for e in sensing["inputs"]}
    assert [(r["plant"], r["controller"], r["sensing"]) for r in sensing["runs"]][:2] == \
        [("paper", "rastc", "perfect"), ("paper", "rastc", "mpu6000")]
    assert {r["scenario"] for r in sensing["runs"]} == set(sensing["scenarios"])


def test_series_hold_the_runs_numbers(outputs):
    res = outputs["paper_results"]["smc"]
    df = read_result(outputs["root"] / "paper" / "series" / "smc.parquet")
    assert len(df) == len(res.t) == 12001
    np.testing.assert_array_equal(df["u_roll"].to_numpy(), res.u[:, 0])
    np.testing.assert_array_equal(df["Z_yaw"].to_numpy(), res.Z[:, 2])
    assert df.attrs["metadata"]["controller"] == "smc" and df.attrs["units"]["u_roll"] == "N m"


def test_studies_without_series_write_a_manifest_only(tmp_path):
    studies.run_cases(tmp_path, cases=("case2",), series=False)
    m = json.loads((tmp_path / "manifest.json").read_text())
    assert not (tmp_path / "series").exists() and len(m["runs"]) == 3 and "series" not in m["runs"][0]
    html = build_report(tmp_path).path.read_text()
    assert "no figures" in html and html.count('class="figure"') == 0


def test_the_study_commands_skip_the_series_on_request(tmp_path, capsys):
    assert main(["paper", "--scenario", str(PAPER), "--out", str(tmp_path / "p"), "--no-series"]) == 0
    assert (tmp_path / "p" / "table1.csv").is_file() and (tmp_path / "p" / "manifest.json").is_file()
    assert not (tmp_path / "p" / "series").exists()
    assert "series/" not in capsys.readouterr().out


# --- decimation -----------------------------------------------------------------------------------------

def test_decimate_keeps_every_span_extremes_within_the_limit():
    rng = np.random.default_rng(3)
    t = np.arange(20001) * 1e-3
    y = np.sin(t) + rng.normal(0, 0.1, t.size)
    y[12345] = 9.0  # a single-sample spike survives
    y[777] = np.nan  # a gap does not hide its span's other samples
    td, yd = decimate(t, y)
    assert len(td) <= MAX_POINTS and np.all(np.diff(td) > 0)
    idx = np.searchsorted(t, td)
    np.testing.assert_array_equal(t[idx], td)
    np.testing.assert_array_equal(y[idx], yd)  # only samples of the curve, none invented
    assert yd.max() == 9.0 and np.nanmin(yd) == np.nanmin(y)
    per = -(-len(t) // (MAX_POINTS // 2))
    for k in (0, 1, 500, (len(t) - 1) // per):  # the last span that holds samples
        span = slice(k * per, min((k + 1) * per, len(t)))
        assert np.nanmax(y[span]) in yd and np.nanmin(y[span]) in yd
    short_t, short_y = decimate(t[:100], y[:100])
    np.testing.assert_array_equal(short_y, y[:100])


# --- the page -------------------------------------------------------------------------------------------

class _Tables(HTMLParser):
    """Every table.data of a page as {data-source: rows of cell text}, the cells' attributes
    (class, title) the same way in ``cells``, every element's URL attributes (src, href) by tag,
    and the text of every h2 and every table's legend (by data-source)."""

    def __init__(self):
        super().__init__()
        self.tables, self.urls, self._rows, self._cell = {}, [], None, None
        self.cells, self._attrs, self.h2, self._h2, self.legends, self._legend = {}, None, [], None, {}, None
        self._source = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("src", "href"):
            if key in a:
                self.urls.append((tag, a[key]))
        if tag == "table" and "data" in (a.get("class") or "").split():
            self._source = a["data-source"]
            self._rows = self.tables.setdefault(self._source, [])
            self._attrs = self.cells.setdefault(self._source, [])
        elif self._rows is not None and tag == "tr":
            self._rows.append([])
            self._attrs.append([])
        elif self._rows is not None and tag in ("td", "th"):
            self._cell = []
            self._attrs[-1].append(a)
        elif tag == "h2":
            self._h2 = []
        elif tag == "div" and a.get("class") == "legend" and self._source is not None:
            self._legend = []

    def handle_data(self, data):
        for part in (self._cell, self._h2, self._legend):
            if part is not None:
                part.append(data)

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._rows[-1].append("".join(self._cell))
            self._cell = None
        elif tag == "table":
            self._rows = None
        elif tag == "h2" and self._h2 is not None:
            self.h2.append("".join(self._h2))
            self._h2 = None
        elif tag == "figure" and self._source is not None:
            if self._legend is not None:
                self.legends[self._source] = "".join(self._legend)
            self._source = self._legend = None


def _parsed(html: str) -> _Tables:
    p = _Tables()
    p.feed(html)
    return p


def _md_rows(path: Path) -> list[list[str]]:
    """The body rows of a ``.md`` table, cell by cell."""
    lines = [ln for ln in path.read_text().splitlines() if ln.startswith("|")][2:]
    return [[c.strip() for c in ln.strip().strip("|").split("|")] for ln in lines]


def test_tables_in_the_page_are_the_csvs_to_4_significant_digits(outputs):
    root, parsed = outputs["root"], _parsed(outputs["html"])
    tables = parsed.tables
    csvs = sorted(p.relative_to(root).as_posix() for p in root.rglob("*.csv"))
    assert sorted(tables) == csvs and "contest/leaderboard.csv" in csvs and "campaign/tiny/summary.csv" in csvs
    for source, rows in tables.items():
        with open(root / source, newline="") as fh:
            raw = list(csv.reader(fh))
        assert rows[0] == raw[0] and len(rows) == len(raw), source
        for shown, attrs, written in zip(rows[1:], parsed.cells[source][1:], raw[1:], strict=True):
            for text, a, value in zip(shown, attrs, written, strict=True):
                if re.fullmatch(r"-?\d+", value) or not re.fullmatch(r"[-+.\deE]+|nan", value):
                    assert text == value, (source, value)  # integers (counts, ranks) and text as written
                elif value == "nan":
                    assert text == "NaN" and a["class"] == "nan" and a["title"].startswith("NaN: "), (source, a)
                else:  # rounded to 4 significant digits, the value as written on hover
                    mantissa = re.sub(r"e.*", "", text).replace("-", "").replace(".", "").lstrip("0")
                    assert len(mantissa) <= 4 and float(text) == float(f"{float(value):.4g}"), (source, value, text)
                    assert a.get("title", value) == value
    for md in root.rglob("table*.md"):  # the studies' tables read as their .md, NaN marked
        source = md.with_suffix(".csv").relative_to(root).as_posix()
        assert tables[source][1:] == [["NaN" if c == "nan" else c for c in r] for r in _md_rows(md)], source
    table1 = dict(zip(tables["paper/table1.csv"][0], tables["paper/table1.csv"][1]))
    raw1 = next(csv.DictReader(open(root / "paper" / "table1.csv")))
    assert table1["controller"] == "rastc" and table1["ise_deg2s"] == f"{float(raw1['ise_deg2s']):.4g}" != \
        raw1["ise_deg2s"]
    board = tables["contest/leaderboard.csv"]
    assert [r[board[0].index("runs")] for r in board[1:]] == ["3"] * (len(board) - 1)  # a count stays whole
    assert "Leaderboard: the tuned laws" in outputs["html"] and "Table 1: performance of the three controllers" \
        in outputs["html"]


def test_the_page_refers_to_nothing_outside_itself(outputs):
    html, urls = outputs["html"], _parsed(outputs["html"]).urls
    assert urls, "the page has its favicon and in-page links"
    for tag, url in urls:
        assert url.startswith(("#", "data:")), (tag, url[:80])
    assert not re.search(r"<(script|link|img|iframe|source|object|embed)\b[^>]*\s(src|href)\s*=\s*[\"']?(https?:)?//",
                         html, re.I)
    assert html.count("<script>") == 2 + outputs["report"].figures  # plotly.js once, the config, one per figure
    assert html.count("* plotly.js v") == 1


def test_the_page_names_version_scenarios_and_input_hashes(outputs):
    html, root = outputs["html"], outputs["root"]
    assert f"tiltri {tiltri.__version__}" in html
    for name in STUDIES:
        m = json.loads((root / name / "manifest.json").read_text())
        for e in m["inputs"]:
            assert e["sha256"] in html and e["path"] in html
        assert _sha256(root / name / "manifest.json") in html  # the files the report read, hashed
    assert "simulation.duration_s" in html and "vehicle.faults[0].effectiveness" in html  # a variant's difference
    assert "Drawn from at most 2000 points per curve" in html


def _figure_specs(html: str) -> list[dict]:
    return [json.loads(m) for m in re.findall(r"var f = (\{.*?\}); Plotly\.newPlot", html)]


def _array(a) -> np.ndarray:
    return np.frombuffer(base64.b64decode(a["bdata"]), dtype=np.dtype(a["dtype"])) if isinstance(a, dict) else \
        np.asarray(a)


def test_figures_draw_the_series(outputs):
    specs = _figure_specs(outputs["html"])
    # paper 4, cases 2, vehicle 2 (one airframe), sensing 2, campaign 2, contest 3
    assert len(specs) == outputs["report"].figures == 15
    front = next(s for s in specs if s["layout"]["title"]["text"].startswith("Median ISE against median energy"))
    board = {(r["law"], r["gains"]): r for r in csv.DictReader(open(outputs["root"] / "contest" / "leaderboard.csv"))}
    for tr in front["data"]:
        law, gains = tr["name"].split(" ")
        r = board[(law, gains)]
        assert _array(tr["x"])[0] == np.float32(float(r["energy_median"]))
        assert _array(tr["y"])[0] == np.float32(float(r["ise_median_deg2s"]))
    roll = next(s for s in specs if s["layout"]["title"]["text"].startswith("Attitude of the three laws"))
    trace = next(tr for tr in roll["data"] if tr["name"] == "rastc" and tr.get("yaxis", "y") == "y")
    df = read_result(outputs["root"] / "paper" / "series" / "rastc.parquet")
    t, y = decimate(df["t"].to_numpy(), np.rad2deg(df["Z_roll"].to_numpy()))
    np.testing.assert_array_equal(_array(trace["x"]), t.astype(np.float32))
    np.testing.assert_array_equal(_array(trace["y"]), y.astype(np.float32))
    for s in specs:
        assert all(len(_array(tr["x"])) <= MAX_POINTS for tr in s["data"] if tr.get("type") != "box")


def test_a_changed_output_is_flagged(outputs, tmp_path):
    copy = tmp_path / "cases"
    shutil.copytree(outputs["root"] / "cases", copy)
    with open(copy / "table2.md", "a") as fh:
        fh.write("\nedited by hand\n")
    html = build_report(copy, tmp_path / "r.html").path.read_text()
    assert "table2.md has changed since the study wrote it" in html
    assert "has changed since" not in outputs["html"]


def test_find_outputs_one_section_per_folder(outputs):
    kinds = [(k, p.relative_to(outputs["root"]).as_posix()) for k, p in find_outputs(outputs["root"])]
    assert kinds == [("study", "paper"), ("study", "cases"), ("study", "vehicle"), ("study", "sensing"),
                     ("campaign", "campaign/tiny"), ("contest", "contest"), ("tables", "other")]
    assert find_outputs(outputs["root"] / "paper") == [("study", outputs["root"] / "paper")]


def test_find_outputs_orders_by_study_not_by_name(tmp_path):
    names = {"a_sensing": {"study": "sensing"}, "b_vehicle": {"study": "vehicle"}, "c_cases": {"study": "cases"},
             "d_paper": {"study": "paper"}, "0_campaign": {"campaign": "x"}}
    for name, manifest in names.items():
        (tmp_path / name).mkdir()
        (tmp_path / name / "manifest.json").write_text(json.dumps(manifest))
    (tmp_path / "0_campaign" / "results").mkdir()
    for name in ("00_contest", "000_tables"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "leaderboard.csv").write_text("law\n")
    (tmp_path / "00_contest" / "contest.json").write_text("{}")
    assert [p.name for _, p in find_outputs(tmp_path)] == ["d_paper", "c_cases", "b_vehicle", "a_sensing",
                                                          "0_campaign", "00_contest", "000_tables"]


def test_sections_follow_the_studies_order(outputs):
    assert _parsed(outputs["html"]).h2 == [
        "The paper's study (Table 1): paper", "The robustness cases (Table 2): cases",
        "The rotor-level vehicle (Table 3): vehicle", "Sensing in the loop (Table 4): sensing",
        "Campaign tiny: campaign/tiny", "Contest tiny: contest", "Tables: other", "Files read"]
    assert outputs["report"].sections == _parsed(outputs["html"]).h2[:-1]


def _counts(html: str) -> str:
    return re.search(r'<span class="counts">(.*?)</span>', html, re.S).group(1).replace("\n", " ")


def test_the_counts_are_the_pages_and_their_plurals_right(outputs, tmp_path):
    html, parsed = outputs["html"], _parsed(outputs["html"])
    n_tables, n_figures = len(parsed.tables), html.count('<div class="figure"')
    assert (n_tables, n_figures) == (outputs["report"].tables, outputs["report"].figures) == (9, 15)
    assert _counts(html) == "7 sections, 9 tables, 15 figures"
    nav = re.findall(r'<li><a href="#s\d+">(.*?)</a> <span class="count">\((.*?)\)</span></li>', html)
    assert nav[0] == ("The paper&#x27;s study (Table 1): paper", "2 tables, 4 figures")
    assert nav[5] == ("Contest tiny: contest", "1 table, 3 figures") and nav[6][1] == "1 table, 0 figures"
    sections = re.findall(r'<section id="s\d+" data-kind="\w+">(.*?)</section>', html, re.S)
    for (title, count), body in zip(nav, sections, strict=True):
        t, f = body.count('<table class="data"'), body.count('<div class="figure"')
        assert count == f"{t} table{'s' * (t != 1)}, {f} figure{'s' * (f != 1)}", title
    assert "study <b>sensing</b>, written by tiltri " in html and "; 6 runs.</p>" in html
    assert "3 held-out test scenarios" in html
    one = tmp_path / "other"
    shutil.copytree(outputs["root"] / "other", one)
    (one / "leaderboard.md").unlink()
    (one / "tuned.json").unlink()
    single = build_report(one).path.read_text()
    assert _counts(single) == "1 section, 1 table, 0 figures" and ">1 file, with their size" in single
    assert f">{len(re.findall('<tr><td>', html.split('<h2>Files read</h2>')[1]))} files, with their size" in html


def test_no_heading_is_left_empty(outputs, tmp_path):
    for folder in ("paper", "contest", "other", "campaign/tiny"):
        html = build_report(outputs["root"] / folder, tmp_path / "r.html").path.read_text()
        h2 = _parsed(html).h2
        assert len(h2) == 2 and h2[1] == "Files read", h2
        assert h2[0] == {"paper": "The paper's study (Table 1)", "contest": "Contest tiny", "other": "Tables",
                         "campaign/tiny": "Campaign tiny"}[folder]
    for html in (outputs["html"], html):
        assert not re.search(r"[:;,]\s*\.?\s*</(h2|a|summary|figcaption|p)>", html)
        assert not re.search(r"<p class=\"meta\">\s*[;,]", html) and "None" not in "".join(_parsed(html).h2)


def test_the_contest_section_has_the_box_plot_of_the_test_scores(outputs):
    from tiltri.contest import read_contest_results, with_variants

    specs = _figure_specs(outputs["html"])
    box = next(s for s in specs if s["layout"]["title"]["text"].startswith("Test-set ISE of every law and gains"))
    contest = outputs["html"][outputs["html"].index("<h2>Contest tiny"):]
    assert box["layout"]["title"]["text"].split("<br>")[0] in contest  # in the contest's section
    df = with_variants(read_contest_results(outputs["root"] / "contest"))
    variants = list(dict.fromkeys(df["variant"]))
    assert len(variants) >= 3 and [tr["type"] for tr in box["data"]] == ["box"] * len(variants)
    assert [tr["name"].split(" (")[0] for tr in box["data"]] == variants
    for tr, name in zip(box["data"], variants):
        g = df[(df["variant"] == name) & (df["status"] == "completed")]
        np.testing.assert_array_equal(_array(tr["y"]), g["ise_deg2s"].to_numpy().astype(np.float32))
    assert box["layout"]["yaxis"]["type"] == "log"


def test_each_column_has_its_meaning_and_unit_beside_the_metrics(outputs):
    from tiltri.campaign.outputs import SUMMARY_COLUMNS
    from tiltri.contest import LEADERBOARD_COLUMNS
    from tiltri.metrics import METRIC_NAMES, RESPONSE_METRIC_NAMES, VEHICLE_METRIC_NAMES
    from tiltri.report.columns import COLUMNS, NAN_REASONS
    from tiltri.studies.cases import CASES_COLUMNS
    from tiltri.studies.sensing import SENSING_COLUMNS
    from tiltri.studies.vehicle import VEHICLE_COLUMNS

    names = {*METRIC_NAMES, *RESPONSE_METRIC_NAMES, *VEHICLE_METRIC_NAMES, *SUMMARY_COLUMNS, *LEADERBOARD_COLUMNS,
             *CASES_COLUMNS, *SENSING_COLUMNS, *VEHICLE_COLUMNS} - {"fault_onsets_s", "recovery_times_s"}
    assert sorted(names - set(COLUMNS)) == []
    assert all(COLUMNS[n][1] for n in names)
    root = outputs["root"]
    for md in root.rglob("table*.md"):  # the unit each study's .md gives a column is the one here
        header = next(csv.reader(open(md.with_suffix(".csv"))))
        labels = [c.strip() for c in next(ln for ln in md.read_text().splitlines() if ln.startswith("|"))
                  .strip().strip("|").split("|")]
        for name, label in zip(header, labels, strict=True):
            unit = re.search(r"\[([^\]]*)\]$", label)
            assert COLUMNS[name][0] == (unit.group(1) if unit else ""), (md.name, name, label)
    legends = _parsed(outputs["html"]).legends
    assert sorted(legends) == sorted(_parsed(outputs["html"]).tables)  # a legend under every table
    t1 = legends["paper/table1.csv"]
    assert "ise_deg2s [deg²·s]: ISE, ∫ ‖e1‖² dt, in degrees" in t1
    assert "energy [N²·m²·s]: control energy" in t1
    assert "Why a cell is" not in t1  # no NaN in Table 1
    resp = legends["paper/table1_response.csv"]
    assert "settling_max_s [s]: the longest 2 % settling time over every axis" in resp
    assert "recovery_s: " + NAN_REASONS["recovery_s"] in resp  # the paper's scenario has no fault onset
    assert "|y − b| > 0.02 |b − a|" in NAN_REASONS["settling_max_s"]
    assert "never settled" in NAN_REASONS["settling_yaw_s"]
    cells = _parsed(outputs["html"]).cells["paper/table1_response.csv"]
    col = tables_index(outputs, "paper/table1_response.csv", "recovery_s")
    assert all(row[col]["class"] == "nan" and NAN_REASONS["recovery_s"] in row[col]["title"] for row in cells[1:])
    board = legends["contest/leaderboard.csv"]  # its .md has other columns: the units come from the mapping
    assert "wilcoxon_p_vs_rastc [-]: p-value" in board and "failure_rate [-]: fraction" in board
    assert "ise_median_deg2s [deg²·s]: median ISE" in board and "CI]" not in board
    assert "score [-]: score [-]" not in legends["other/leaderboard.csv"]
    assert "score [-]" in legends["other/leaderboard.csv"]


def tables_index(outputs, source: str, column: str) -> int:
    return _parsed(outputs["html"]).tables[source][0].index(column)


def test_cli_writes_the_default_file_and_bad_folders_exit_2(outputs, tmp_path, capsys):
    folder = tmp_path / "paper"
    shutil.copytree(outputs["root"] / "paper", folder)
    assert main(["report", str(folder)]) == 0
    out = capsys.readouterr().out
    assert (folder / "report.html").is_file() and f"wrote {folder / 'report.html'} (1 section, 2 tables, 4 figures, " \
        in out
    assert main(["report", str(folder), "--output", str(tmp_path / "x" / "r.html")]) == 0
    assert (tmp_path / "x" / "r.html").is_file()

    assert main(["report", str(tmp_path / "nowhere")]) == 2
    assert capsys.readouterr().err == f"error: {tmp_path / 'nowhere'}: no such folder\n"
    empty = tmp_path / "empty"
    (empty / "sub").mkdir(parents=True)
    (empty / "sub" / "notes.txt").write_text("nothing a report reads\n")
    assert main(["report", str(empty)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {empty}: holds no tiltri outputs") and "manifest.json" in err
    assert not (empty / "report.html").exists()
    (folder / "series" / "rastc.parquet").unlink()
    assert main(["report", str(folder)]) == 2
    assert "rastc.parquet: missing (the manifest lists it)" in capsys.readouterr().err
    (folder / "manifest.json").write_text('{"study": "paper", "runs": [')
    assert main(["report", str(folder)]) == 2
    assert "manifest.json: is not valid JSON" in capsys.readouterr().err


# --- in a real browser ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def browser():
    if not (CHROMIUM.is_file() and CHROMEDRIVER.is_file()):
        if os.environ.get("CI"):
            pytest.fail("Debian's chromium and chromium-driver are missing: `make browser` installs them")
        pytest.skip("needs /usr/bin/chromium and /usr/bin/chromedriver (`make browser`)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)  # with the driver's path too: Selenium Manager is never asked
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu",
                "--window-size=1280,1000", "--hide-scrollbars"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)
    driver.set_page_load_timeout(120)
    yield driver
    driver.quit()


def test_the_page_in_chromium(outputs, browser):
    from PIL import Image
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    url = outputs["report"].path.resolve().as_uri()
    browser.get(url)
    figures = browser.find_elements(By.CSS_SELECTOR, "div.figure")
    assert len(figures) == outputs["report"].figures == 15
    WebDriverWait(browser, 60).until(
        lambda d: all(f.find_elements(By.CSS_SELECTOR, ".main-svg") for f in figures))

    severe = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert severe == [], severe

    requested = []
    for entry in browser.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg["method"] == "Network.requestWillBeSent":
            requested.append(msg["params"]["request"]["url"])
    assert url in requested
    assert all(u == url or u.startswith("data:") for u in requested), [u[:80] for u in requested]

    specs = _figure_specs(outputs["html"])
    for fig, spec in zip(figures, specs, strict=True):
        drawn = fig.find_elements(By.CSS_SELECTOR, ".scatterlayer .trace, .boxlayer .trace")
        assert len(drawn) == len(spec["data"]), fig.get_attribute("data-title")
        browser.execute_script("arguments[0].scrollIntoView(true);", fig)
        img = Image.open(io.BytesIO(fig.screenshot_as_png)).convert("RGB")
        pixels = np.asarray(img).reshape(-1, 3)
        rgb = pixels.astype(np.int32)
        colours, counts = np.unique(rgb[:, 0] << 16 | rgb[:, 1] << 8 | rgb[:, 2], return_counts=True)  # one int a colour
        assert img.width > 600 and img.height > 250, (fig.get_attribute("data-title"), img.size)
        assert len(colours) > 1 and counts.max() < 0.99 * len(pixels), fig.get_attribute("data-title")
        coloured = np.ptp(pixels.astype(int), axis=1) > 60  # saturated pixels: curves, not text or grid
        assert coloured.sum() >= 50, fig.get_attribute("data-title")


def test_figure_titles_clear_the_mode_bar(outputs, browser):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    browser.get(outputs["report"].path.resolve().as_uri())
    figures = browser.find_elements(By.CSS_SELECTOR, "div.figure")
    WebDriverWait(browser, 60).until(lambda d: all(f.find_elements(By.CSS_SELECTOR, ".main-svg") for f in figures))
    box = """var r = arguments[0].querySelector(arguments[1]); if (!r) return null;
             r = r.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom];"""
    apart = lambda a, b: a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]  # noqa: E731
    assert len(figures) == 15
    for fig in figures:
        name = fig.get_attribute("data-title")
        browser.execute_script("arguments[0].scrollIntoView(true);", fig)
        ActionChains(browser).move_to_element(fig).perform()  # the mode bar shows while the pointer is on the plot
        title, modebar, legend = (browser.execute_script(box, fig, s) for s in (".gtitle", ".modebar", ".legend"))
        whole = browser.execute_script("var r = arguments[0].getBoundingClientRect(); "
                                       "return [r.left, r.top, r.right, r.bottom];", fig)
        assert title and modebar and modebar[2] - modebar[0] > 50 and modebar[3] - modebar[1] > 10, name
        assert apart(title, modebar) and title[1] >= modebar[3], (name, title, modebar)  # below the mode bar's band
        assert legend is None or apart(title, legend), (name, title, legend)
        assert whole[0] <= title[0] and title[2] <= whole[2] and whole[1] <= title[1], (name, title, whole)
