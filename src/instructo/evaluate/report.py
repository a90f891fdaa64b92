"""An evaluation's files: ``evaluation.json`` (the figures) and ``report.html`` (plots and failed frames).

The plots are PNGs drawn with matplotlib (which comes with Drake), headless (Agg): success
over the perturbation sizes, histograms of the position and tilt errors against their
tolerances, and one plot per factor that varied (``factor-NAME.png``: the success rate in each
band of the factor, with its 95% Wilson interval). The final camera frame of every failed scene
is written as ``frames/scene-NNN.png`` and its animation (the scene replayed) as
``frames/scene-NNN.gif``. The page says what was judged and what was not.
"""

from __future__ import annotations

import html
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from instructo.evaluate.statistics import FACTORS

__all__ = ["write_report"]


def write_report(
    evaluation: Mapping[str, Any],
    frames: Mapping[int, bytes],
    out: Path | str,
    animations: Mapping[int, bytes] | None = None,
) -> dict[str, Path]:
    """Write ``evaluation.json``, ``report.html``, the plots and the failed scenes' frames and
    animations (GIF bytes by scene index) into ``out``."""
    folder = Path(out)
    (folder / "frames").mkdir(parents=True, exist_ok=True)
    paths = {"json": folder / "evaluation.json", "html": folder / "report.html"}
    paths["json"].write_text(json.dumps(evaluation, indent=2))
    frame_paths = {}
    for index, png in sorted(frames.items()):
        frame_paths[index] = folder / "frames" / f"scene-{index:03d}.png"
        frame_paths[index].write_bytes(png)
    animation_paths = {}
    for index, gif in sorted((animations or {}).items()):
        animation_paths[index] = folder / "frames" / f"scene-{index:03d}.gif"
        animation_paths[index].write_bytes(gif)
    paths |= _plots(evaluation, folder)
    paths["html"].write_text(_html(evaluation, frame_paths, animation_paths, paths, folder))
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
        name = "tilt" if key == "angle_deg" else key.split("_")[0]
        top = max([limit or 0.0, *values]) * 1.05 or 1.0  # bins from 0 to past the tolerance
        axes.hist(values, bins=20, range=(0.0, top), color="tab:blue", alpha=0.8)
        if limit is not None:
            axes.axvline(limit, color="tab:red", linestyle="--", label=f"tolerance {limit:g} {unit}")
            axes.legend(loc="best")
        axes.set_xlabel(f"{name} error ({unit})")
        axes.set_ylabel("scenes")
    figure.suptitle("relation errors at the end of each scene")
    figure.tight_layout()
    paths["error_plot"] = folder / "errors.png"
    figure.savefig(paths["error_plot"], dpi=100)
    plt.close(figure)

    for factor, bands in evaluation.get("by_factor", {}).items():
        figure, axes = plt.subplots(figsize=(4.5, 3.2))
        centres = [(b["low"] + b["high"]) / 2.0 for b in bands]
        rates = [b["rate"] for b in bands]
        below = [b["rate"] - b["interval"][0] for b in bands]
        above = [b["interval"][1] - b["rate"] for b in bands]
        axes.errorbar(centres, rates, yerr=[below, above], fmt="o", capsize=4, color="tab:blue")
        for band, x in zip(bands, centres, strict=True):
            axes.hlines(band["rate"], band["low"], band["high"], color="tab:blue", alpha=0.5)
            axes.annotate(f"{band['succeeded']}/{band['scenes']}", (x, band["rate"]), textcoords="offset points",
                          xytext=(6, 6), fontsize=8)
        axes.set_ylim(-0.05, 1.05)
        axes.set_xlabel(FACTORS[factor][0])
        axes.set_ylabel("success rate (95% Wilson)")
        figure.tight_layout()
        paths[f"factor_{factor}"] = folder / f"factor-{factor}.png"
        figure.savefig(paths[f"factor_{factor}"], dpi=100)
        plt.close(figure)
    return paths


def _html(
    evaluation: Mapping[str, Any],
    frames: Mapping[int, Path],
    animations: Mapping[int, Path],
    paths: Mapping[str, Path],
    folder: Path,
) -> str:
    e = html.escape
    varied = evaluation.get("variation") is not None
    rows = []
    for scene in evaluation["per_scene"]:
        errors = scene.get("errors", {})
        variation = scene.get("variation") or {}
        extra = (
            "<td>{fr}</td><td>{ma}</td><td>{cm}</td><td>{cd}</td>".format(
                fr=variation.get("friction_scale", ""),
                ma=variation.get("mass_scale", ""),
                cm=variation.get("camera_error_mm", ""),
                cd=variation.get("camera_error_deg", ""),
            )
            if varied
            else ""
        )
        rows.append(
            "<tr class='{cls}'><td>{i}</td><td>{st}</td><td>{mv}</td><td>{tn}</td>{extra}<td>{pos}</td><td>{ang}</td>"
            "<td>{yaw}</td><td>{by}</td><td>{wall}</td><td>{reason}</td></tr>".format(
                cls="ok" if scene["status"] == "succeeded" else "bad",
                i=scene["index"],
                st=e(scene["status"]),
                mv=scene["perturbation"]["max_cm"],
                tn=scene["perturbation"]["max_deg"],
                extra=extra,
                pos=errors.get("position_cm", ""),
                ang=errors.get("angle_deg", ""),
                yaw=errors.get("yaw_change_deg", ""),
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
        f"<figcaption>scene {index}: the end</figcaption></figure>"
        + (
            f"<figure><img class='animation' src='{e(animations[index].relative_to(folder).as_posix())}' width='320'>"
            f"<figcaption>scene {index}: the camera while it ran</figcaption></figure>"
            if index in animations
            else ""
        )
        for index, path in sorted(frames.items())
    )
    judged = evaluation.get("judged", {})
    judged_items = "".join(f"<li>{e(item)}</li>" for item in judged.get("judged", ()))
    not_judged_items = "".join(f"<li>{e(item)}</li>" for item in judged.get("not_judged", ()))
    factor_plots = "".join(
        f"<img class='factor' src='{e(path.name)}' alt='{e(name)}'>"
        for name, path in paths.items()
        if name.startswith("factor_")
    )
    low, high = evaluation.get("success_interval", (0.0, 1.0))
    mapping = e(json.dumps(evaluation["mapping"]))
    variation = evaluation.get("variation")
    varied_text = (
        f" Each scene also drew: friction within &plusmn;{variation['friction_pct']:g}%, mass within "
        f"&plusmn;{variation['mass_pct']:g}%, a camera calibration error up to {variation['camera_offset_mm']:g} mm "
        f"and {variation['camera_turn_deg']:g} deg."
        if variation
        else ""
    )
    faults = evaluation.get("faults")
    faults_text = f" Faults injected: {e(json.dumps(faults))}." if faults else ""
    extra_heads = (
        "<th>friction scale</th><th>mass scale</th><th>camera error (mm)</th><th>camera error (deg)</th>"
        if varied
        else ""
    )
    phases = evaluation.get("phases_median_s", {})
    phase_text = ", ".join(f"{name} {value:.2f} s" for name, value in phases.items())
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>{e(evaluation['skill'])}: evaluation</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 2rem; max-width: 70rem; }}
table {{ border-collapse: collapse; }} td, th {{ padding: .2rem .6rem; border-bottom: 1px solid #ddd; }}
tr.bad td {{ color: #b00; }} figure {{ display: inline-block; margin: .5rem; }}
</style></head><body>
<h1>{e(evaluation['skill'])} {mapping}: {evaluation['succeeded']}/{evaluation['scenes']} scenes succeeded
({evaluation['success_rate'] * 100:.0f}%; 95% interval {low * 100:.0f}-{high * 100:.0f}%)</h1>
<p class="interval">Success rate {evaluation['success_rate']:.2f}, 95% Wilson interval [{low:.3f}, {high:.3f}]
over {evaluation['scenes']} scenes: with this many scenes, the true rate could be anywhere in it.</p>
<p>seed {evaluation['seed']}, bricks moved up to {evaluation['jitter_cm']} cm and turned up to
{evaluation['jitter_deg']} deg.{varied_text}{faults_text} Backend {e(evaluation['backend'])} with
{evaluation['workers']} workers; {evaluation['wall_s']:.1f} s, {evaluation['scenes_per_minute']:.2f} scenes per
minute (median per scene: {e(phase_text)}).</p>
<h2>What is judged, and what is not</h2>
<p>A scene succeeds when all of these hold (the relation the skill produced when taught:
{e(json.dumps(evaluation['relation']['offsets']))}):</p>
<ul class="judged">{judged_items}</ul>
<p>Reported, not judged:</p><ul class="not-judged">{not_judged_items}</ul>
<h2>Failures by reason</h2><ul>{failures or '<li>none</li>'}</ul>
<img src="{e(paths['success_plot'].name)}"> <img src="{e(paths['error_plot'].name)}">
<h2>Success by factor</h2>{factor_plots or '<p>no factor varied</p>'}
<h2>Scenes</h2>
<table><tr><th>scene</th><th>status</th><th>max move (cm)</th><th>max turn (deg)</th>{extra_heads}
<th>position error (cm)</th><th>tilt error (deg)</th><th>yaw change (deg, not judged)</th><th>bystander (mm)</th>
<th>wall (s)</th><th>reason</th></tr>
{''.join(rows)}</table>
<h2>The failed scenes: their last camera frame and the camera while they ran</h2>{shots or '<p>none failed</p>'}
</body></html>
"""
