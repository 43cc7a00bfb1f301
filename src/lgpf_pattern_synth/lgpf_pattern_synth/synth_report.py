"""lgpf-synth-eval's one-file HTML report (lgpf_ros.html_report): per K a table of every backend x
shape (ok count, each metric's mean +- std), bar charts of the metrics by shape, the paper's
Table II for the same shapes, the notes, and the picture grid embedded.

Input is the summary lgpf-synth-eval prints with --json: {K: {row: {shape: {"n", "ok", metric:
[mean, std], "first_error"?}}}}.
"""
from __future__ import annotations

from pathlib import Path

from lgpf_ros.html_report import BarChart, Picture, Section, Table, write_report

SKIP = ("n", "ok", "first_error")
CHARTED = ("clip", "letter", "chamfer", "coverage")   # the scores people compare first


def _metrics(summary, labels) -> list[str]:
    """Every metric some entry has: in the order of labels, then the others as they first appear."""
    seen = []
    for per_shape in summary.values():
        for entry in per_shape.values():
            seen += [m for m in entry if m not in SKIP and m not in seen]
    return [m for m in labels if m in seen] + [m for m in seen if m not in labels]


def _cell(entry, metric) -> str:
    return "%.3f ± %.3f" % tuple(entry[metric]) if metric in entry else "–"


def k_section(k, shapes, summary, labels) -> Section:
    metrics = _metrics(summary, labels)
    columns = ["backend", "shape", "ok"] + [labels.get(m, m) for m in metrics]
    rows = [[row, s, f"{per[s]['ok']}/{per[s]['n']}"] + [_cell(per[s], m) for m in metrics]
            for row, per in summary.items() for s in shapes]
    section = Section(f"K = {k} robots", tables=[Table(columns, rows, "mean ± std over the successful samples; "
                                                              "', all': over every sample, a failed one scoring 0")])
    errors = [f"{row}, {s}: {per[s]['first_error']}" for row, per in summary.items() for s in shapes
              if per[s].get("first_error")]
    section.text += [f"first error: {e}" for e in errors]
    for m in (m for m in CHARTED if m in metrics):
        series = {row: [per[s][m][0] if m in per[s] else float("nan") for s in shapes] for row, per in summary.items()}
        errs = {row: [per[s][m][1] if m in per[s] else 0.0 for s in shapes] for row, per in summary.items()}
        section.charts.append(BarChart(f"{labels.get(m, m)} by shape, K = {k}", list(shapes), series, errs))
    return section


def paper_section(shapes) -> Section | None:
    from .quality.paper import TABLE_II, table_ii
    rows = []
    for model in TABLE_II:
        refs = [table_ii(model, s.upper() if len(s) == 1 else s) for s in shapes]
        if any(refs):
            rows.append([model] + ["%.3f ± %.3f" % r if r else "–" for r in refs])
    if not rows:
        return None
    return Section("Paper, Table II (CLIP score, mean ± std; GPT-4 etc. with the paper's template)",
                   tables=[Table(["model", *shapes], rows)])


def write_synth_report(path, shapes, summary_by_k, notes=(), png=None, labels=None) -> Path:
    """Write the report to path and return it; labels maps metric keys to column names."""
    labels = labels or {}
    sections = [k_section(k, shapes, summary, labels) for k, summary in summary_by_k.items()]
    paper = paper_section(shapes)
    if paper is not None:
        sections.append(paper)
    if png:
        sections.append(Section("Sampled patterns", pictures=[Picture(Path(png), "rows: backend and K; "
                                                                     "columns: shapes; the first samples")]))
    return write_report(path, "lgpf-synth-eval: pattern quality", sections,
                        intro=[n for n in notes if n] + [f"shapes: {', '.join(shapes)}"])
