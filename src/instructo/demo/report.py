"""The demo's pictures and report: a captioned frame per step, a contact sheet, Markdown and HTML."""

from __future__ import annotations

import html
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from instructo.demo.experiment import DemoRun

CAPTION_HEIGHT = 34


def captioned(image: Any, caption: str) -> Image.Image:
    """The frame with its instruction written under it."""
    frame = Image.fromarray(np.asarray(image, dtype=np.uint8))
    out = Image.new("RGB", (frame.width, frame.height + CAPTION_HEIGHT), "white")
    out.paste(frame, (0, 0))
    draw = ImageDraw.Draw(out)
    font = _font(15)
    draw.text((10, frame.height + 8), caption, fill=(20, 20, 20), font=font)
    return out


def contact_sheet(frames: list[Image.Image], columns: int = 3, scale: float = 0.5) -> Image.Image:
    """All captioned frames in a grid."""
    if not frames:
        raise ValueError("no frames for a contact sheet")
    w, h = int(frames[0].width * scale), int(frames[0].height * scale)
    rows = math.ceil(len(frames) / columns)
    sheet = Image.new("RGB", (columns * w + (columns + 1) * 6, rows * h + (rows + 1) * 6), (235, 235, 235))
    for i, frame in enumerate(frames):
        r, c = divmod(i, columns)
        sheet.paste(frame.resize((w, h), Image.Resampling.LANCZOS), (6 + c * (w + 6), 6 + r * (h + 6)))
    return sheet


def write_report(run: DemoRun, out_dir: str | Path) -> dict[str, Path]:
    """Write frames, the contact sheet and the report; returns their paths by kind."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    frames = [captioned(run.start_image, "0. the scene before any instruction")]
    names = ["00-start.png"]
    for step in run.steps:
        if step.image is None:
            continue
        frames.append(captioned(step.image, f"{step.index}. {step.instruction}"))
        names.append(f"{step.index:02d}-{_slug(step.instruction)}.png")
    for frame, name in zip(frames, names, strict=True):
        frame.save(out / name)
    contact_sheet(frames).save(out / "contact-sheet.png")
    (out / "report.md").write_text(_markdown(run, names))
    (out / "report.html").write_text(_html(run, names))
    return {
        "frames": out,
        "contact_sheet": out / "contact-sheet.png",
        "markdown": out / "report.md",
        "html": out / "report.html",
    }


def _markdown(run: DemoRun, frames: list[str]) -> str:
    lines = [
        f"# {run.experiment.title}",
        "",
        f"Result: **{'every object at its goal' if run.ok else 'NOT all goals met'}** "
        f"in {run.wall_time:.1f} s wall time for {run.robot_time:.1f} s of robot time "
        f"(real-time factor {run.real_time_factor:.2f}).",
        "",
    ]
    if run.skill_note:
        lines += [f"Note: {run.skill_note}", ""]
    lines += ["## Instructions", "", "| # | instruction | status | duration (s) | reason |", "|---|---|---|---|---|"]
    for s in run.steps:
        lines.append(f"| {s.index} | `{s.instruction}` | {s.status} | {s.duration:.1f} | {s.reason} |")
    lines += [
        "",
        f"## {run.experiment.goal_caption} (within {run.experiment.tolerance * 1000:g} mm)",
        "",
        "| object | goal x, y (m) | final x, y, z (m) | error (cm) | tilt (deg) | ok |",
        "|---|---|---|---|---|---|",
    ]
    for b in run.bricks:
        lines.append(
            f"| {b.name} | {b.goal[0]:.3f}, {b.goal[1]:.3f} | {b.position[0]:.3f}, {b.position[1]:.3f}, "
            f"{b.position[2]:.3f} | {b.error * 100:.2f} | {math.degrees(b.tilt):.2f} | {'yes' if b.ok else 'NO'} |"
        )
    lines += ["", "## Frames", "", "![contact sheet](contact-sheet.png)", ""]
    lines += [f"![{name}]({name})" for name in frames]
    return "\n".join(lines) + "\n"


def _html(run: DemoRun, frames: list[str]) -> str:
    rows = "".join(
        f"<tr><td>{s.index}</td><td><code>{html.escape(s.instruction)}</code></td>"
        f"<td class='{s.status}'>{s.status}</td><td>{s.duration:.1f}</td><td>{html.escape(s.reason)}</td></tr>"
        for s in run.steps
    )
    bricks = "".join(
        f"<tr><td>{b.name}</td><td>{b.goal[0]:.3f}, {b.goal[1]:.3f}</td>"
        f"<td>{b.position[0]:.3f}, {b.position[1]:.3f}, {b.position[2]:.3f}</td><td>{b.error * 100:.2f}</td>"
        f"<td>{math.degrees(b.tilt):.2f}</td><td class='{'succeeded' if b.ok else 'failed'}'>"
        f"{'yes' if b.ok else 'NO'}</td></tr>"
        for b in run.bricks
    )
    figures = "".join(f"<figure><img src='{n}' alt='{n}'></figure>" for n in frames)
    verdict = "every object at its goal" if run.ok else "NOT all goals met"
    title = html.escape(run.experiment.title)
    caption = html.escape(f"{run.experiment.goal_caption} (within {run.experiment.tolerance * 1000:g} mm)")
    note = f"<p class='note'>{html.escape(run.skill_note)}</p>" if run.skill_note else ""
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>instructo: {html.escape(run.experiment.skill)}</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 2rem auto; max-width: 1100px; color: #222; }}
table {{ border-collapse: collapse; margin: 1rem 0; }} td, th {{ border: 1px solid #ccc; padding: .3rem .6rem; }}
.succeeded {{ color: #1a7f37; font-weight: 600; }} .failed, .stopped {{ color: #b42318; font-weight: 600; }}
figure {{ display: inline-block; margin: .3rem; }} img {{ max-width: 340px; border: 1px solid #ddd; }}
.note {{ background: #fff7e0; padding: .5rem; }}
</style></head><body>
<h1>{title}</h1>
<p><b>{verdict}</b> in {run.wall_time:.1f} s wall time for {run.robot_time:.1f} s of robot time
(real-time factor {run.real_time_factor:.2f}).</p>{note}
<h2>Instructions</h2>
<table><tr><th>#</th><th>instruction</th><th>status</th><th>duration (s)</th><th>reason</th></tr>{rows}</table>
<h2>{caption}</h2>
<table><tr><th>object</th><th>goal x, y (m)</th><th>final x, y, z (m)</th><th>error (cm)</th><th>tilt (deg)</th>
<th>ok</th></tr>{bricks}</table>
<h2>Frames</h2>{figures}
</body></html>
"""


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")[:60]


def _font(size: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        return ImageFont.load_default()
