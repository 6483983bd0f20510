"""One-file reports of a run or a speed sweep: the verdict first, then provenance, scenario,
modes, maxima / envelopes and figures.

:func:`write_report` writes either one self-contained HTML file (figures embedded as base64
PNG data URIs, no external files) or Markdown with the PNG figures in a folder beside it.  The
report of ``RUN.h5`` is ``RUN.report.html`` (``RUN.report.md``) beside it by default; the report
of a study folder is ``report.html`` inside it.  Each report records the results it was made
from, and an existing report of *other* results is not overwritten unless ``force=True``.
The report is built as a list of blocks (headings, paragraphs, tables, figures) rendered by
:func:`to_html` or :func:`to_markdown`.

Values are SI in the data; tables show display units (mm, mrad, kN, km/h).

>>> write_report("results.h5")                              # doctest: +SKIP
>>> write_report("study/", "study.md", markdown=True)       # doctest: +SKIP
"""

from __future__ import annotations

import base64
import html
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Report", "default_report_path", "result_report", "study_report", "to_html",
           "to_markdown", "to_toml", "write_report"]


@dataclass
class Report:
    """Blocks of a report, in order: ``("h2", text)``, ``("p", text)``, ``("pre", text)``,
    ``("table", header, rows)``, ``("figure", name, png_bytes, caption)``."""

    title: str
    blocks: list = field(default_factory=list)
    made_from: str = ""  # the results file or study folder, recorded in the written file

    def h2(self, text: str) -> None:
        self.blocks.append(("h2", text))

    def p(self, text: str) -> None:
        self.blocks.append(("p", text))

    def pre(self, text: str) -> None:
        self.blocks.append(("pre", text))

    def table(self, header: list, rows: list) -> None:
        self.blocks.append(("table", list(header), [list(r) for r in rows]))

    def figure(self, name: str, png: bytes, caption: str = "") -> None:
        self.blocks.append(("figure", name, png, caption))


# -- rendering ----------------------------------------------------------------------------------
_CSS = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em;font-size:0.9em}
th,td{border:1px solid #bbb;padding:2px 8px;text-align:right}th{background:#eee}
td:first-child,th:first-child{text-align:left}pre{background:#f6f6f6;padding:0.6em;
overflow-x:auto;font-size:0.8em}img{max-width:100%}.fail{color:#b00;font-weight:bold}
figure{margin:1em 0}figcaption{font-size:0.85em;color:#555}"""


def to_html(report: Report) -> str:
    """A self-contained HTML page (figures as ``data:image/png;base64`` URIs)."""
    e = html.escape
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           f'<meta name="vbi3d-results" content="{e(report.made_from)}">',
           f"<title>{e(report.title)}</title><style>{_CSS}</style></head><body>",
           f"<h1>{e(report.title)}</h1>"]
    for b in report.blocks:
        kind = b[0]
        if kind == "h2":
            out.append(f"<h2>{e(b[1])}</h2>")
        elif kind == "p":
            out.append(f"<p>{e(b[1])}</p>")
        elif kind == "pre":
            out.append(f"<pre>{e(b[1])}</pre>")
        elif kind == "table":
            out.append("<table><thead><tr>" + "".join(f"<th>{e(str(h))}</th>" for h in b[1])
                       + "</tr></thead><tbody>")
            for row in b[2]:
                cells = "".join(
                    f'<td class="fail">{e(str(c))}</td>' if str(c) == "FAIL"
                    else f"<td>{e(str(c))}</td>" for c in row)
                out.append(f"<tr>{cells}</tr>")
            out.append("</tbody></table>")
        elif kind == "figure":
            data = base64.b64encode(b[2]).decode("ascii")
            out.append(f'<figure><img alt="{e(b[1])}" src="data:image/png;base64,{data}">'
                       f"<figcaption>{e(b[3])}</figcaption></figure>")
    out.append("</body></html>")
    return "\n".join(out)


def to_markdown(report: Report, files_dir: Path, link_prefix: str) -> str:
    """Markdown; each figure is written to ``files_dir/<name>.png`` and linked."""
    out = [f"<!-- vbi3d-results: {report.made_from} -->", f"# {report.title}", ""]
    for b in report.blocks:
        kind = b[0]
        if kind == "h2":
            out += [f"## {b[1]}", ""]
        elif kind == "p":
            out += [b[1], ""]
        elif kind == "pre":
            out += ["```", b[1], "```", ""]
        elif kind == "table":
            out.append("| " + " | ".join(_md_cell(h) for h in b[1]) + " |")
            out.append("|" + "|".join("---" for _ in b[1]) + "|")
            out += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in b[2]]
            out.append("")
        elif kind == "figure":
            files_dir.mkdir(parents=True, exist_ok=True)
            (files_dir / f"{b[1]}.png").write_bytes(b[2])
            out += [f"![{b[3] or b[1]}]({link_prefix}/{b[1]}.png)", ""]
    return "\n".join(out)


def _md_cell(c) -> str:
    return str(c).replace("|", "\\|").replace("\n", " ")


def default_report_path(source, *, markdown: bool = False) -> Path:
    """``RUN.report.html`` beside ``RUN.h5``; ``report.html`` inside a study folder."""
    ext = ".md" if markdown else ".html"
    src = Path(source)
    if src.is_dir():
        return src / f"report{ext}"
    return src.with_name(src.stem + ".report" + ext)


_MARKER = re.compile(r'<meta name="vbi3d-results" content="([^"]*)">|<!-- vbi3d-results: (.*?) -->')


def _made_from(path: Path) -> str | None:
    """The results a report file was made from; None for a file that is not a vbi3d report."""
    try:
        head = path.read_text(encoding="utf-8", errors="replace")[:4000]
    except OSError:
        return None
    m = _MARKER.search(head)
    return None if m is None else html.unescape(m.group(1) or m.group(2) or "")


def write_report(source, path: str | Path | None = None, *, markdown: bool = False,
                 force: bool = False, figures: bool = True) -> Path:
    """Write the report of a results file (HDF5) or a study folder.

    Parameters
    ----------
    source : str, Path or Result
        ``RESULTS.h5`` (or a loaded Result) or a sweep folder holding ``envelope.csv``.
    path : str or Path, optional
        The report file; default :func:`default_report_path` (``RESULTS.report.html``).
    markdown : bool
        Markdown + PNG files (in ``<stem>_files/`` beside it) instead of one HTML file.
    force : bool
        Overwrite an existing file that is not a report of these results.
    figures : bool
        Draw the figures of a run's report (the slow part); tables only when False.

    Raises
    ------
    InputError
        When ``path`` exists and is not a report of ``source`` (unless ``force``).
    """
    from vbi3d.config import InputError
    from vbi3d.solve.result import Result, load

    if isinstance(source, Result):
        made_from = str(source.attrs.get("results_file", "")) or "a Result in memory"
        if path is None:
            raise ValueError("give the report's path for a Result in memory")
    else:
        made_from = str(Path(source).resolve())
    path = Path(path) if path else default_report_path(source, markdown=markdown)
    if path.exists() and not force:
        other = _made_from(path)
        if other != made_from:
            what = f"the report of {other}" if other else "not a vbi3d report of these results"
            raise InputError(str(path), "", f"exists and is {what}; choose another file (-o) "
                                            "or overwrite it with --force")
    if isinstance(source, Result):
        rep = result_report(source, figures=figures)
    elif Path(source).is_dir():
        rep = study_report(Path(source))
    else:
        rep = result_report(_load_result(source, load), name=Path(source).name, figures=figures)
    rep.made_from = made_from
    path.parent.mkdir(parents=True, exist_ok=True)
    if markdown:
        files = path.with_name(path.stem + "_files")
        text = to_markdown(rep, files, files.name)
    else:
        text = to_html(rep)
    path.write_text(text, encoding="utf-8")
    return path


def _load_result(path, load):
    from vbi3d.config import InputError

    try:
        return load(path)
    except InputError:
        raise
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(str(path), "", f"not a vbi3d results file ({exc})") from None


# -- figures --------------------------------------------------------------------------------
def _png(plot, *args) -> bytes | None:
    """Run a ``plot_*(…, path)`` function into memory; None when it has nothing to plot."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "fig.png"
        out = plot(*args, p)
        if out is None or not p.is_file():
            return None
        return p.read_bytes()


def _fmt(v, digits: int = 4) -> str:
    if v is None:
        return "–"
    if isinstance(v, str):
        return v
    v = float(v)
    if not math.isfinite(v):
        return "–" if math.isnan(v) else str(v)
    return f"{v:.{digits}g}"


# -- a run ------------------------------------------------------------------------------------
def result_report(result, *, name: str = "", figures: bool = True) -> Report:
    """The verdict (checks with utilisation), provenance, run, scenario (TOML), modes, maxima,
    the checks' sources and notes, and time-history figures of one run."""
    from vbi3d.post import plots

    a = result.attrs
    src = str(a.get("scenario_source", ""))
    rep = Report(f"vbi3d report: {name or Path(src).name or 'result'}")
    table = _checks_block(rep, result)
    _provenance_block(rep, a, name)
    t = result.time
    rep.h2("Run")
    rep.table(["item", "value"], [
        ["status", a.get("status", "")],
        ["message", a.get("message", "") or "–"],
        ["interaction", a.get("interaction", "")],
        ["dimension", a.get("dimension", "")],
        ["coupling", a.get("coupling", "")],
        ["time step [s]", _fmt(a.get("dt_s"))],
        ["steps", str(t.size)],
        ["duration [s]", _fmt(t[-1] - t[0] if t.size else 0.0)],
    ])
    warns = json.loads(a.get("warnings", "[]") or "[]")
    for w in warns:
        rep.p(f"warning: {w}")
    _scenario_block(rep, a.get("scenario"))
    _modes_block(rep, result)
    _summary_block(rep, result)
    _sources_block(rep, table)
    if not figures:
        return rep
    rep.h2("Figures")
    for kind, caption in (("sections", "Deck sections: displacements and accelerations"),
                          ("vehicles", "Car-body accelerations"),
                          ("contact", "Wheel loads, wheel-load ratio, lateral forces"),
                          ("modal", "Modal coordinates")):
        png = _png(plots.PLOT_KINDS[kind], result)
        if png:
            rep.figure(kind, png, caption)
    try:
        sc = plots.bridge_of(result)
        rep.figure("modes", _png(plots.plot_modes, sc.bridge), "Mode shapes along the deck axis")
    except Exception as exc:  # the bridge cannot be rebuilt (moved mode file, ...)
        rep.p(f"mode shapes not drawn: {exc}")
    return rep


_PROVENANCE = (("vbi3d_version", "vbi3d version"), ("created_utc", "created (UTC)"),
               ("scenario_sha256", "scenario SHA-256"), ("platform", "platform"),
               ("scenario_source", "scenario file"))


def _provenance_block(rep: Report, attrs: dict, name: str = "") -> None:
    rep.h2("Provenance")
    rows = [["results file", name]] if name else []
    rows += [[label, str(attrs[k])] for k, label in _PROVENANCE if attrs.get(k)]
    missing = [label for k, label in _PROVENANCE[:4] if not attrs.get(k)]
    rep.table(["item", "value"], rows)
    if missing:
        rep.p("not recorded in the results file: " + ", ".join(missing))


def _scenario_block(rep: Report, text) -> None:
    rep.h2("Scenario")
    if not text:
        rep.p("the result does not store its scenario")
        return
    data = json.loads(text) if isinstance(text, str) else text
    rep.p("As stored in the results file, in the scenario file's own format (TOML):")
    rep.pre(to_toml(data))


def to_toml(data: dict) -> str:
    """TOML text of a scenario dict (tables, arrays of tables, inline tables, scalars, arrays),
    the form ``tomllib.loads`` reads back to the same dict."""
    out: list[str] = []

    def value(v) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, int | float):
            return repr(float(v)) if isinstance(v, float) else str(v)
        if isinstance(v, str):
            return json.dumps(v, ensure_ascii=False)
        if isinstance(v, list | tuple):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{_key(k)} = {value(x)}" for k, x in v.items()) + " }"
        return json.dumps(str(v))

    def table(d: dict, prefix: str) -> None:
        scalars = {k: v for k, v in d.items() if not _is_table(v)}
        for k, v in scalars.items():
            out.append(f"{_key(k)} = {value(v)}")
        for k, v in d.items():
            if isinstance(v, dict) and _is_table(v):
                name = f"{prefix}{_key(k)}"
                out.extend(["", f"[{name}]"])
                table(v, name + ".")
            elif _is_table(v):  # array of tables
                name = f"{prefix}{_key(k)}"
                for item in v:
                    out.extend(["", f"[[{name}]]"])
                    table(item, name + ".")

    table(data, "")
    return "\n".join(out).strip() + "\n"


def _is_table(v) -> bool:
    """Sub-tables are written as [table] (dicts) and [[array]] (non-empty lists of dicts); a
    dict inside a list stays inline."""
    if isinstance(v, dict):
        return True
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def _modes_block(rep: Report, result) -> None:
    modal = result.data.get("bridge", {}).get("modal", {})
    f = np.asarray(modal.get("frequencies_hz", []), dtype=float)
    rep.h2("Modes")
    if not f.size:
        rep.p("no modal data")
        return
    types = [str(x) for x in modal.get("types", ["?"] * f.size)]
    zeta = np.asarray(modal.get("damping_ratio", np.full(f.size, np.nan)), dtype=float)
    q = np.asarray(modal.get("q", np.zeros((0, f.size))))
    peak = np.max(np.abs(q), axis=0) if q.size else np.full(f.size, np.nan)
    rep.table(["mode", "f [Hz]", "type", "damping ratio [–]", "max |q| [kg^½ m]"],
              [[i + 1, f"{f[i]:.4f}", types[i], _fmt(zeta[i], 3), _fmt(peak[i], 3)]
               for i in range(f.size)])


def _summary_block(rep: Report, result) -> None:
    s = result.summary()
    rep.h2("Maxima")
    rows = [[name, _fmt(v["x_m"]), _fmt(1e3 * v["max_down_uz_m"]), _fmt(1e3 * v["max_abs_uy_m"]),
             _fmt(1e3 * v["max_abs_rx_rad"]), _fmt(v["max_abs_az_m_s2"]),
             _fmt(v["max_abs_ay_m_s2"])] for name, v in s["sections"].items()]
    rep.table(["section", "x [m]", "max uz down [mm]", "max |uy| [mm]", "max |rx| [mrad]",
               "max |az| [m/s²]", "max |ay| [m/s²]"], rows)
    if s["vehicles"] and result.attrs.get("interaction") != "moving-load":
        rep.table(["vehicle", "max |body az| [m/s²]", "max |body ay| [m/s²]"],
                  [[u, _fmt(v.get("max_abs_body_az_m_s2")), _fmt(v.get("max_abs_body_ay_m_s2"))]
                   for u, v in s["vehicles"].items()])
    rows = [["min wheel-load ratio Q/Q0 [–]", _fmt(s.get("min_wheel_load_ratio"))],
            ["max wheel unloading dQ/Q0 [–]", _fmt(s.get("max_wheel_unloading"))],
            ["steps with a lifted wheel", _fmt(s.get("wheel_lift_steps"))],
            ["max wheel lift [mm]", _fmt(1e3 * (s.get("max_lift_m") or 0.0))],
            ["coupling iterations per step", _fmt(s.get("iterations_per_step"), 3)],
            ["max iterations", _fmt(s.get("max_iterations"))]]
    rep.table(["quantity", "value"], rows)


def _checks_block(rep: Report, result):
    from vbi3d.post.checks import check_result
    from vbi3d.post.verdict import display

    table = check_result(result)
    rep.h2("Verdict")
    rep.p(table.verdict + " (ballasted deck, comfort level 'very good', LM71 with Phi_3 and "
          "alpha = 1; 'vbi3d check' has the options).")
    rows = []
    for r in table.rows:
        k, unit = display(r.unit, r.limit)
        use = "inf" if not math.isfinite(r.utilisation) else f"{100 * r.utilisation:.0f}%"
        lim = ("≥ " if r.bound == "lower" else "") + _fmt(k * r.limit)
        rows.append([r.name, _fmt(k * r.value), lim, unit, use,
                     "pass" if r.passed else "FAIL", r.where])
    rep.table(["check", "value", "limit", "unit", "utilisation", "result", "where"], rows)
    if table.skipped:
        rep.table(["check not evaluated", "reason"], [[n, w] for n, w in table.skipped])
    for n in table.notes:
        rep.p(f"note: {n}")
    return table


def _sources_block(rep: Report, table) -> None:
    rep.h2("Checks")
    rep.p("The source (standard and clause) and the notes of each check of the verdict.")
    rep.table(["check", "source", "note"], [[r.name, r.source, r.note or "–"]
                                            for r in table.rows])


# -- a study ----------------------------------------------------------------------------------
def study_report(folder: Path) -> Report:
    """Study, scenario, modes, envelope peaks and table, screening checks and envelope figures."""
    from vbi3d.post import plots
    from vbi3d.post.deck import dynamic_effect_limit
    from vbi3d.post.envelope import Envelope

    folder = Path(folder)
    env = Envelope.read_study(folder)
    meta = {}
    if (folder / "study.json").is_file():
        meta = json.loads((folder / "study.json").read_text())
    rep = Report(f"vbi3d study report: {folder.name}")
    speeds = np.asarray(env["speed_kmh"], dtype=float) if "speed_kmh" in env else np.zeros(0)
    sc = _study_scenario(meta)
    if speeds.size:
        _study_verdict(rep, env, dynamic_effect_limit(sc))
    rep.h2("Study")
    rows = [["folder", str(folder)], ["scenario file", str(meta.get("scenario_source", "–"))],
            ["cases", str(len(env))]]
    if speeds.size:
        rows.append(["speeds [km/h]", f"{speeds.min():g} … {speeds.max():g} "
                                      f"({np.unique(speeds).size} speeds)"])
    if "seed" in env:
        rows.append(["seeds", str(np.unique(env["seed"]).size)])
    rep.table(["item", "value"], rows)
    _scenario_block(rep, meta.get("scenario") and json.dumps(meta["scenario"], default=str))
    _study_modes(rep, sc)
    _envelope_blocks(rep, env)
    rep.h2("Figures")
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        for p in plots.plot_envelope(env, tmp, fmt="png", title=folder.name):
            rep.figure(p.stem, p.read_bytes(), p.stem.replace("envelope_", "envelope: "))
    return rep


def _study_verdict(rep: Report, env, dynamic_limit=None) -> None:
    """Verdict over the cases: each checked column's worst case against its limit."""
    from vbi3d.post.plots import LOWER_BOUND_COLUMNS, _column_label, display, envelope_limit

    speed = np.asarray(env["speed_kmh"], dtype=float)
    cols = [c for c in env.names if c.startswith("check.")]
    deck_check = any(c.startswith("check.deck_vertical_acceleration") for c in cols)
    cols += [c for c in env.names if not c.startswith("check.") and (
        c in ("body.max_abs_az_m_s2", "max_wheel_unloading_1", "max_wheel_lift_m")
        or (c.endswith(".max_abs_az_m_s2") and not c.startswith("body.") and not deck_check))]
    rows, failed = [], 0
    for c in cols:
        y = np.asarray(env[c], dtype=float)
        if not np.isfinite(y).any():
            continue
        k, lab = display(env.units.get(c, ""), float(np.nanmax(np.abs(y))))
        lim = envelope_limit(c, speed)
        if c.startswith("check.dynamic_effect") and dynamic_limit is not None:
            lim = dynamic_limit
        if lim is None:
            i = int(np.nanargmax(np.abs(y)))
            rows.append([_column_label(c, env.units.get(c, ""), with_unit=False),
                         _fmt(k * y[i]), "–", lab, "–", "(no limit in the envelope)",
                         f"at {speed[i]:g} km/h"])
            continue
        limit = np.broadcast_to(np.asarray(lim[0], float), y.shape)
        with np.errstate(divide="ignore", invalid="ignore"):
            lower = c.startswith(LOWER_BOUND_COLUMNS)
            use = np.where(lower, limit / y, np.abs(y) / limit)
            use = np.where(np.isnan(use), 0.0, use)
        i = int(np.nanargmax(use))
        ok = use[i] <= 1.0
        failed += not ok
        rows.append([_column_label(c, env.units.get(c, ""), with_unit=False), _fmt(k * y[i]),
                     ("≥ " if lower else "") + _fmt(k * limit[i]), lab,
                     "inf" if not math.isfinite(use[i]) else f"{100 * use[i]:.0f}%",
                     "pass" if ok else "FAIL", f"at {speed[i]:g} km/h ({lim[1]})"])
    rep.h2("Verdict (the envelope's checks)")
    rep.p(("FAIL" if failed else "PASS") + f": {len(rows) - failed} of {len(rows)} rows pass "
          "in every case. The check columns are each case's governing values of 'vbi3d check' "
          "(its defaults; a check a case could not evaluate has no value); section "
          "accelerations are unfiltered peaks at the output sections, shown only where the "
          "deck-acceleration check is not in the envelope. Run 'vbi3d check' on a case kept "
          "with 'vbi3d sweep --keep-histories' for the reasons and notes.")
    rep.table(["quantity", "worst value", "limit", "unit", "utilisation", "result",
               "where (limit)"], rows)


def _study_scenario(meta: dict):
    """The study's Scenario rebuilt from study.json, or the reason it cannot be."""
    if not meta.get("scenario"):
        return "the study does not store its scenario"
    try:
        from vbi3d.scenario import Scenario

        return Scenario.from_dict(meta["scenario"], source=str(meta.get("scenario_source", "")))
    except Exception as exc:
        return f"the bridge could not be rebuilt ({exc})"


def _study_modes(rep: Report, sc) -> None:
    rep.h2("Modes")
    if isinstance(sc, str):
        rep.p(f"modes not listed: {sc}")
        return
    b = sc.bridge
    rep.table(["mode", "f [Hz]", "type", "damping ratio [–]"],
              [[i + 1, f"{b.frequencies[i]:.4f}", b.types[i], _fmt(b.damping[i], 3)]
               for i in range(b.n_modes)])


def _envelope_blocks(rep: Report, env) -> None:
    from vbi3d.post.plots import _column_label, column_magnitude, display, envelope_groups

    speed = np.asarray(env["speed_kmh"], dtype=float)
    rep.h2("Envelope peaks")
    rows = []
    for group, cols in envelope_groups(env).items():
        for c in cols:
            y = np.asarray(env[c], dtype=float)
            if not np.isfinite(y).any():
                continue
            low = c.split(".")[-1].startswith("min_")
            i = int(np.nanargmin(y) if low else np.nanargmax(y))
            k, lab = display(env.units[c], float(np.nanmax(np.abs(y))))
            rows.append([group, _column_label(c, env.units[c], with_unit=False),
                         "min" if low else "max",
                         _fmt(k * y[i]), lab, _fmt(speed[i])])
    rep.table(["group", "quantity", "", "value", "unit", "at [km/h]"], rows)

    rep.h2("Envelope")
    shown = [c for c in env.names if env[c].dtype.kind in "fiu" or c == "status"]
    header = []
    factor = {}
    for c in shown:
        mag = column_magnitude(env, c) if env[c].dtype.kind in "fiu" else None
        factor[c] = display(env.units.get(c, ""), mag)[0]
        header.append(c if c in ("speed_kmh", "seed", "status") else
                      _column_label(c, env.units.get(c, ""), magnitude=mag))
    rows = []
    for i in range(len(env)):
        row = []
        for c in shown:
            v = env[c][i]
            k = factor[c]
            row.append(str(v) if env[c].dtype.kind not in "f" else
                       _fmt(v if c == "speed_kmh" else k * v))
        rows.append(row)
    rep.table(header, rows)
