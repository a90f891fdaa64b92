"""An evaluation's files: ``evaluation.json`` (the figures) and ``report.html`` (plots and failed frames).

The plots are PNGs drawn with matplotlib (which comes with Drake), headless (Agg): success
over the perturbation sizes, and histograms of the position and angle errors against their
tolerances. The final camera frame of every failed scene is written as ``frames/scene-NNN.png``.
"""

from __future__ import annotations

import html
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = ["write_report"]


def write_report(evaluation: Mapping[str, Any], frames: Mapping[int, bytes], out: Path | str) -> dict[str, Path]:
    """Write ``evaluation.json``, ``report.html``, the plots and the failed scenes' frames into ``out``."""
    folder = Path(out)
    (folder / "frames").mkdir(parents=True, exist_ok=True)
    paths = {"json": folder / "evaluation.json", "html": folder / "report.html"}
    paths["json"].write_text(json.dumps(evaluation, indent=2))
    frame_paths = {}
    for index, png in sorted(frames.items()):
        frame_paths[index] = folder / "frames" / f"scene-{index:03d}.png"
        frame_paths[index].write_bytes(png)
    paths |= _plots(evaluation, folder)
    paths["html"].write_text(_html(evaluation, frame_paths, paths, folder))
    return paths


def _plots(evaluation: Mapping[str, Any], folder: Path) -> dict[str, Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenes = evaluation["per_scene"]
    ok = [s["status"] == "succeeded" for s in scenes]
    move = [s["perturbation"]["max_cm"] for s in scenes]
    turn = [s["perturbation"]["max_deg"] for s in scenes]
    paths = {}

    figure, axes = plt.subplots(figsize=(5.5, 4.0))
    for passed, color, label in ((True, "tab:green", "succeeded"), (False, "tab:red", "failed")):
        xs = [m for m, o in zip(move, ok, strict=True) if o is passed]
        ys = [t for t, o in zip(turn, ok, strict=True) if o is passed]
        axes.scatter(xs, ys, c=color, label=f"{label} ({len(xs)})", s=40, alpha=0.8)
    axes.set_xlabel("largest brick move in the scene (cm)")
    axes.set_ylabel("largest brick turn in the scene (deg)")
    axes.set_title(f"{evaluation['skill']}: success over perturbation size")
    axes.legend(loc="best")
    figure.tight_layout()
    paths["success_plot"] = folder / "success.png"
    figure.savefig(paths["success_plot"], dpi=100)
    plt.close(figure)

    figure, (left, right) = plt.subplots(1, 2, figsize=(9.0, 3.5))
    tolerance = evaluation.get("tolerances", {})
    for axes, key, unit, limit in (
        (left, "position_cm", "cm", tolerance.get("position_cm")),
        (right, "angle_deg", "deg", tolerance.get("angle_deg")),
    ):
        values = [s["errors"][key] for s in scenes if s.get("errors", {}).get(key) is not None]
        top = max([limit or 0.0, *values]) * 1.05 or 1.0  # bins from 0 to past the tolerance
        axes.hist(values, bins=20, range=(0.0, top), color="tab:blue", alpha=0.8)
        if limit is not None:
            axes.axvline(limit, color="tab:red", linestyle="--", label=f"tolerance {limit:g} {unit}")
            axes.legend(loc="best")
        axes.set_xlabel(f"{key.split('_')[0]} error ({unit})")
        axes.set_ylabel("scenes")
    figure.suptitle("relation errors at the end of each scene")
    figure.tight_layout()
    paths["error_plot"] = folder / "errors.png"
    figure.savefig(paths["error_plot"], dpi=100)
    plt.close(figure)
    return paths


def _html(evaluation: Mapping[str, Any], frames: Mapping[int, Path], paths: Mapping[str, Path], folder: Path) -> str:
    e = html.escape
    rows = []
    for scene in evaluation["per_scene"]:
        errors = scene.get("errors", {})
        rows.append(
            "<tr class='{cls}'><td>{i}</td><td>{st}</td><td>{mv}</td><td>{tn}</td><td>{pos}</td><td>{ang}</td>"
            "<td>{by}</td><td>{wall}</td><td>{reason}</td></tr>".format(
                cls="ok" if scene["status"] == "succeeded" else "bad",
                i=scene["index"],
                st=e(scene["status"]),
                mv=scene["perturbation"]["max_cm"],
                tn=scene["perturbation"]["max_deg"],
                pos=errors.get("position_cm", ""),
                ang=errors.get("angle_deg", ""),
                by=errors.get("bystander_mm", ""),
                wall=scene.get("wall_s", ""),
                reason=e(scene.get("reason", "")),
            )
        )
    failures = "".join(
        f"<li>{e(reason)}: scenes {', '.join(str(i) for i in indices)}</li>"
        for reason, indices in evaluation["failures"].items()
    )
    shots = "".join(
        f"<figure><img src='{e(path.relative_to(folder).as_posix())}' width='320'>"
        f"<figcaption>scene {index}</figcaption></figure>"
        for index, path in sorted(frames.items())
    )
    mapping = e(json.dumps(evaluation["mapping"]))
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>{e(evaluation['skill'])}: evaluation</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 2rem; max-width: 70rem; }}
table {{ border-collapse: collapse; }} td, th {{ padding: .2rem .6rem; border-bottom: 1px solid #ddd; }}
tr.bad td {{ color: #b00; }} figure {{ display: inline-block; margin: .5rem; }}
</style></head><body>
<h1>{e(evaluation['skill'])} {mapping}: {evaluation['succeeded']}/{evaluation['scenes']} scenes succeeded
({evaluation['success_rate'] * 100:.0f}%)</h1>
<p>seed {evaluation['seed']}, bricks moved up to {evaluation['jitter_cm']} cm and turned up to
{evaluation['jitter_deg']} deg; backend {e(evaluation['backend'])} with {evaluation['workers']} workers;
{evaluation['wall_s']:.1f} s, {evaluation['scenes_per_minute']:.2f} scenes per minute.</p>
<p>A scene succeeds when every step succeeded, no bystander moved more than
{evaluation['tolerances']['bystander_mm']:g} mm, and the moved objects end within
{evaluation['tolerances']['position_cm']:g} cm and {evaluation['tolerances']['angle_deg']:g} deg of the relation
the skill produced when it was taught: {e(json.dumps(evaluation['relation']['offsets']))}.</p>
<h2>Failures by reason</h2><ul>{failures or '<li>none</li>'}</ul>
<img src="{e(paths['success_plot'].name)}"> <img src="{e(paths['error_plot'].name)}">
<h2>Scenes</h2>
<table><tr><th>scene</th><th>status</th><th>max move (cm)</th><th>max turn (deg)</th><th>position error (cm)</th>
<th>angle error (deg)</th><th>bystander (mm)</th><th>wall (s)</th><th>reason</th></tr>
{''.join(rows)}</table>
<h2>Final camera frames of the failed scenes</h2>{shots or '<p>none failed</p>'}
</body></html>
"""
