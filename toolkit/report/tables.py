"""Summary tables in the three forms a paper needs: Markdown (reading), CSV (re-use) and LaTeX
(booktabs, for `\\input`), from the same rows and the same labels (toolkit.report.labels)."""

from __future__ import annotations

from pathlib import Path

from toolkit.files import write_text_atomic
from toolkit.report.labels import decimals, label


def present(rows: list[dict], columns: list[str]) -> list[str]:
    """The columns that have a value in at least one row, in the given order."""
    return [c for c in columns if any(c in r and r[c] != "" for r in rows)]


def fmt(value, column: str = "") -> str:
    if isinstance(value, float):
        if column:
            return f"{value:,.{decimals(column)}f}" if decimals(column) == 0 else f"{value:.{decimals(column)}f}"
        return f"{value:.0f}" if abs(value) >= 1000 else f"{value:.4g}"
    return str(value)


def markdown_table(rows: list[dict], columns: list[str]) -> str:
    """A Markdown table with labelled headers (unit, direction arrow) and numbers right-aligned."""
    columns = present(rows, columns)
    numeric = [any(isinstance(r.get(c), float) for r in rows) for c in columns]
    lines = ["| " + " | ".join(label(c) for c in columns) + " |",
             "|" + "|".join("---:" if n else "---" for n in numeric) + "|"]
    lines += ["| " + " | ".join(fmt(r.get(c, "")) for c in columns) + " |" for r in rows]
    return "\n".join(lines)


def write_csv_and_latex(out: Path, tables: list[tuple[str, list[dict], list[str]]]) -> None:
    """summary.csv (every part's table, machine column names, a `part` column) and summary.tex
    (one booktabs tabular per part, labelled headers, fixed decimals per metric)."""
    import pandas as pd

    frames = []
    tex = ["% Produced by `sumie report`: one table per part; needs \\usepackage{booktabs}.", ""]
    for part, rows, columns in tables:
        columns = present(rows, columns)
        numeric = [c for c in columns if all(isinstance(r.get(c), float) for r in rows if r.get(c, "") != "")]
        frame = pd.DataFrame([{c: r.get(c, "") for c in columns} for r in rows], columns=columns)
        for c in numeric:  # a column blank for some rows (thesis values) is still a number column
            frame[c] = pd.to_numeric(frame[c], errors="coerce")
        frames.append(frame.assign(part=part)[["part", *columns]])
        styler = frame.style.hide(axis="index").format(
            {c: (lambda v, c=c: fmt(v, c).replace(",", "{,}")) for c in numeric}, escape="latex", na_rep="")
        styler = styler.relabel_index([label(c, latex=True).replace("%", r"\%") for c in columns], axis="columns")
        align = "".join("r" if c in numeric else "l" for c in columns)
        tex += [f"% part: {part}", styler.to_latex(hrules=True, column_format=align), ""]
    write_text_atomic(out / "summary.csv", pd.concat(frames).to_csv(index=False, float_format="%.6g"))
    write_text_atomic(out / "summary.tex", "\n".join(tex))
