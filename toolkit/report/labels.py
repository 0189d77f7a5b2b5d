"""What each column is called in a table or on a chart axis: name, unit and which way is better.

One map for the Markdown, CSV and LaTeX tables and the charts, so a figure and a table never
disagree about a metric's name or direction (the metric cards in the README define them)."""

from __future__ import annotations

UP, DOWN = "\u2191", "\u2193"

# column -> (label, unit or "", direction: UP = higher is better, DOWN = lower, "" = descriptive)
METRIC_LABELS: dict[str, tuple[str, str, str]] = {
    "vertices": ("vertices", "", ""), "faces": ("faces", "", ""),
    "thesis_vertices": ("vertices (dissertation)", "", ""), "thesis_fps": ("fps (dissertation)", "", ""),
    "preprocess_s": ("preprocess", "s", DOWN), "frame_ms": ("frame time", "ms", DOWN), "eval_s": ("metrics", "s", DOWN),
    "hausdorff_max_pct": ("Hausdorff max", "% diag", DOWN),
    "edge_precision": ("edge precision", "", UP), "edge_recall": ("edge recall", "", UP), "edge_f1": ("edge F1", "", UP),
    "contour_covered_by_one": ("contour by one stroke", "", UP),
    "contour_covered_each": ("each contour by one stroke", "", UP),
    "contour_breaks_per_100px": ("contour breaks", "/100 px", DOWN),
    "ssim": ("SSIM", "", UP), "psnr_db": ("PSNR", "dB", UP), "faceting_index": ("faceting", "", DOWN),
    "back_face_leak": ("back-face leak", "", DOWN), "painting_likeness": ("painting likeness", "", UP),
    "likeness_distance": ("likeness distance", "", DOWN), "inside_references": ("inside references", "", UP),
    "tone_emd_median": ("tone EMD", "", DOWN), "coverage": ("ink coverage", "", ""),
    "endpoints_per_100px": ("stroke endpoints", "/100 px", DOWN), "stroke_count": ("strokes", "", ""),
    "temporal_ratio": ("temporal ratio", "", DOWN), "warping_error": ("warping error", "", DOWN),
    "flicker_ratio": ("flicker ratio", "", ""), "budget_faces": ("budget", "faces", ""),
    "target_distance": ("style distance to the painting", "", DOWN), "target_likeness": ("likeness to the painting", "", UP),
}
DECIMALS = {"vertices": 0, "faces": 0, "thesis_vertices": 0, "thesis_fps": 0, "budget_faces": 0, "frame_ms": 2,
            "psnr_db": 1, "preprocess_s": 2, "eval_s": 2}


def label(column: str, *, latex: bool = False) -> str:
    """'edge F1 ↑', 'frame time (ms) ↓'; sweep columns as their key ('wobble'); LaTeX arrows."""
    if column.startswith("sweep:"):
        return column.split(".")[-1].replace("_", " ")
    name, unit, direction = METRIC_LABELS.get(column, (column.replace("_", " "), "", ""))
    arrow = {UP: r"$\uparrow$", DOWN: r"$\downarrow$"}.get(direction, "") if latex else direction
    return " ".join(part for part in (name, f"({unit})" if unit else "", arrow) if part)


def decimals(column: str) -> int:
    return DECIMALS.get(column, 3)
