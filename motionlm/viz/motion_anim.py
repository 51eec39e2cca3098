"""Animate a Motion with a skeleton: a side view and a top view that follow the walker.

Each animation frame draws the skeleton's bones (grey), the limbs in contact in red with a dot at
their contact point, the floor, and the motion's other surfaces (handrails as lines, tables and
beams as boxes) in both views. The views follow the pelvis along the walk in pages ``window_m``
wide: a view moves on by half its width when the pelvis leaves its middle half (each page's
axes, ticks and surfaces are drawn once and the bodies blitted onto them); the title gives the time, the support pose and, for a synthesised motion
(``meta["plan_tokens"]`` with ``pose_start_s``), the planned shape pose. ``events`` (time,
label) are written under the title from their time on for ``event_show_s`` seconds (re-planning
events of a walk demo). Written with Pillow (GIF, one palette, no dithering) or ffmpeg (MP4),
at ``fps`` frames per second of motion time.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from motionlm.errors import ConfigError  # noqa: E402
from motionlm.motion.record import LIMBS, Motion  # noqa: E402
from motionlm.segmentation.taxonomy import support_name  # noqa: E402

CONTACT_COLOUR = "red"
BODY_COLOUR = "0.3"
SUPPORT_COLOUR = "tab:brown"
#: limb -> skeleton joints whose bone to their parent is drawn in the contact colour while in contact
_LIMB_JOINTS = {"LF": ("knee_L", "ankle_L", "toe_L"), "RF": ("knee_R", "ankle_R", "toe_R"),
                "LH": ("elbow_L", "wrist_L", "hand_L"), "RH": ("elbow_R", "wrist_R", "hand_R")}


#: the drawing's flat colours, always in the GIF's palette (the event text's blue appears later)
_GIF_COLOURS = (CONTACT_COLOUR, BODY_COLOUR, SUPPORT_COLOUR, "tab:blue", "0.5", "white", "black")


def _write_gif(frames, path: Path, fps: float) -> None:
    """The frames as a GIF (Pillow), each mapped without dithering onto one palette: the first
    frame's colours and the drawing's own flat colours (the contact red, the event blue)."""
    from PIL import Image

    images, palette = [], None
    for rgb in frames:
        img = Image.fromarray(rgb)
        if palette is None:
            w = rgb.shape[1]
            swatch = (np.array([matplotlib.colors.to_rgb(c) for c in _GIF_COLOURS]) * 255).round().astype(np.uint8)
            stripe = np.repeat(swatch, -(-w // len(swatch)), axis=0)[:w]  # (w, 3): every colour, side by side
            probe = np.concatenate([rgb, np.broadcast_to(stripe, (4, w, 3))])  # the first frame, 4 rows of them below
            palette = Image.fromarray(probe).quantize(colors=128, method=Image.Quantize.MEDIANCUT,
                                                      dither=Image.Dither.NONE)
        images.append(img.quantize(palette=palette, dither=Image.Dither.NONE))
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:], duration=round(1000.0 / fps), loop=0)


def _write_mp4(frames, path: Path, fps: float) -> None:
    """The frames piped to ffmpeg (``animation.ffmpeg_path``) as an H.264 MP4."""
    import shutil
    import subprocess

    exe = shutil.which(matplotlib.rcParams["animation.ffmpeg_path"])
    if exe is None:
        raise ConfigError(f"animate_motion: {path.name}: writing an .mp4 needs ffmpeg, which is not on the PATH "
                          "(install it, or write a .gif)")
    proc = None
    try:
        for rgb in frames:
            if proc is None:
                h, w = rgb.shape[:2]
                proc = subprocess.Popen([exe, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
                                         "-s", f"{w}x{h}", "-r", f"{fps:g}", "-i", "-", "-vf",
                                         "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", "-f", "mp4",
                                         str(path)], stdin=subprocess.PIPE, stderr=subprocess.PIPE)
            proc.stdin.write(rgb.tobytes())
    finally:
        if proc is not None:
            _, err = proc.communicate()
            if proc.returncode != 0:
                raise ConfigError(f"animate_motion: ffmpeg failed writing {path.name}: {err.decode(errors='replace')[-500:]}")


def _draw_surfaces(ax_side, ax_top, motion: Motion) -> None:
    for s in motion.surfaces:
        if s.kind == "floor":
            ax_side.axhline(s.height_m, color="0.5", lw=1.0)
        elif s.shape == "segment":
            (x0, y0, z0), (x1, y1, z1) = s.p0_m, s.p1_m
            ax_side.plot([x0, x1], [z0, z1], color=SUPPORT_COLOUR, lw=2.5, solid_capstyle="butt")
            ax_top.plot([x0, x1], [y0, y1], color=SUPPORT_COLOUR, lw=2.5, solid_capstyle="butt")
        elif s.shape == "box":
            (cx, cy, top), (hx, hy) = s.center_m, s.half_extent_m
            ax_side.add_patch(Rectangle((cx - hx, 0.0), 2 * hx, top, color=SUPPORT_COLOUR, alpha=0.25, lw=0))
            ax_top.add_patch(Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, color=SUPPORT_COLOUR, alpha=0.25, lw=0))


def animate_motion(motion: Motion, path: str | os.PathLike, *, fps: float = 10.0, width_px: int = 640,
                   window_m: float = 3.0, contacts: Mapping[str, Sequence[bool]] | None = None,
                   events: Sequence[tuple[float, str]] = (), event_show_s: float = 1.5, title: str | None = None,
                   dpi: int = 80, marks_m: Sequence[tuple[float, str]] = ()) -> Path:
    """Write the side-and-top animation of ``motion`` to ``path`` (.gif or .mp4); returns the path.

    contacts: limb -> (T,) bool, the contacts to mark (default ``motion.contacts_truth``; none
    where neither is given). fps: animation frames per second of motion time (frames are picked
    from the motion's, nearest in time). width_px: the animation's width in pixels (the height
    follows from the views' extents). window_m: the width of the walk shown around the pelvis.
    """
    path = Path(path)
    if motion.skeleton is None:
        raise ConfigError("animate_motion: the motion has no skeleton to draw")
    if path.suffix.lower() not in (".gif", ".mp4"):
        raise ConfigError(f"animate_motion: {path.name}: write a .gif or an .mp4")
    if not fps > 0 or width_px < 100:
        raise ConfigError(f"animate_motion: fps must be > 0 and width_px >= 100, got {fps}, {width_px}")
    sk = motion.skeleton
    names = list(sk.names)
    P = sk.p_world_m
    track = contacts if contacts is not None else (motion.contacts_truth or {})
    on = {limb: np.asarray(track.get(limb, np.zeros(motion.n_frames, bool)), dtype=bool) for limb in LIMBS}
    t = motion.times_s
    picks = np.unique(np.searchsorted(t, np.arange(t[0], t[-1] + 1e-9, 1.0 / fps)).clip(0, motion.n_frames - 1))
    tokens = motion.meta.get("plan_tokens")
    starts = np.asarray(motion.meta.get("pose_start_s", []), dtype=float)
    pelvis = motion.points_world_m["pelvis"]
    z_top = max(2.0, float(np.max(P[..., 2])) + 0.1)
    y_half = max(0.5, float(np.max(np.abs(P[..., 1]))) + 0.1,
                 *[abs(float(c)) + 0.1 for s in motion.surfaces if s.shape == "segment" for c in (s.p0_m[1], s.p1_m[1])])
    w_in = width_px / dpi
    left_in, right_in, top_in, bottom_in, gap_in = 0.55, 0.15, 0.35, 0.4, 0.3
    ax_w = w_in - left_in - right_in
    side_h, top_h = ax_w * (z_top + 0.05) / window_m, ax_w * 2 * y_half / window_m
    h_in = side_h + top_h + top_in + bottom_in + gap_in
    fig = plt.figure(figsize=(w_in, h_in), dpi=dpi)
    ax_side = fig.add_axes((left_in / w_in, (bottom_in + top_h + gap_in) / h_in, ax_w / w_in, side_h / h_in))
    ax_top = fig.add_axes((left_in / w_in, bottom_in / h_in, ax_w / w_in, top_h / h_in))
    for ax in (ax_side, ax_top):
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    ax_side.set_ylabel("z (m)", fontsize=8)
    ax_top.set_ylabel("y (m)", fontsize=8)
    ax_top.set_xlabel("x along the walk (m)", fontsize=8)
    _draw_surfaces(ax_side, ax_top, motion)
    for x_m, text in marks_m:
        for ax in (ax_side, ax_top):
            ax.axvline(x_m, color="tab:blue", ls=":", lw=1.2)
        ax_side.text(x_m, 1.02, text, transform=ax_side.get_xaxis_transform(), fontsize=7, color="tab:blue",
                     ha="center", va="bottom", clip_on=True)
    bones = [(j, p) for j, p in enumerate(sk.parents) if p >= 0]
    contact_bone = {limb: [k for k, (j, _) in enumerate(bones) if names[j] in _LIMB_JOINTS[limb]] for limb in LIMBS}
    side_lines = [ax_side.plot([], [], color=BODY_COLOUR, lw=2)[0] for _ in bones]
    top_lines = [ax_top.plot([], [], color=BODY_COLOUR, lw=2)[0] for _ in bones]
    dots_side = ax_side.scatter([], [], s=30, color=CONTACT_COLOUR, zorder=5)
    dots_top = ax_top.scatter([], [], s=30, color=CONTACT_COLOUR, zorder=5)
    head = names.index("head") if "head" in names else None
    head_side = ax_side.scatter([], [], s=120, color=BODY_COLOUR, zorder=4)
    head_top = ax_top.scatter([], [], s=120, color=BODY_COLOUR, zorder=4)
    heading = fig.text(0.5, 1.0 - 0.5 * top_in / h_in, "", fontsize=9, ha="center", va="center")
    event_text = ax_side.text(0.01, 0.97, "", transform=ax_side.transAxes, fontsize=8, va="top", color="tab:blue")
    ax_side.set_ylim(-0.05, z_top)
    ax_top.set_ylim(-y_half, y_half)
    moving = side_lines + top_lines + [dots_side, dots_top, head_side, head_top, heading, event_text]
    for a in moving:
        a.set_animated(True)  # left out of a page's background, drawn per frame
    # pages: the view [lo, lo + window_m] holds the pelvis in its middle half; lo steps by window_m / 2
    step_m = window_m / 2
    origin_m = float(pelvis[0, 0]) - window_m / 4
    page_of = np.floor((pelvis[picks, 0] - origin_m) / step_m).astype(int)

    def draw(f: int):
        p = P[f]
        red = {k for limb in LIMBS if on[limb][f] for k in contact_bone[limb]}
        for k, (j, q) in enumerate(bones):
            colour = CONTACT_COLOUR if k in red else BODY_COLOUR
            side_lines[k].set_data([p[q, 0], p[j, 0]], [p[q, 2], p[j, 2]])
            side_lines[k].set_color(colour)
            top_lines[k].set_data([p[q, 0], p[j, 0]], [p[q, 1], p[j, 1]])
            top_lines[k].set_color(colour)
        held = [motion.points_world_m[limb][f] for limb in LIMBS if on[limb][f]]
        pts = np.array(held).reshape(-1, 3)
        dots_side.set_offsets(pts[:, [0, 2]])
        dots_top.set_offsets(pts[:, [0, 1]])
        if head is not None:
            head_side.set_offsets([p[head, [0, 2]]])
            head_top.set_offsets([p[head, [0, 1]]])
        support = support_name(limb for limb in LIMBS if on[limb][f])
        label = f"{title + '   ' if title else ''}t = {t[f]:5.2f} s   support {support}"
        if tokens and starts.size == len(tokens):
            i = int(np.clip(np.searchsorted(starts, t[f], side="right") - 1, 0, len(tokens) - 1))
            label += f"   plan pose {i + 1}/{len(tokens)}: {tokens[i]}"
        heading.set_text(label)
        shown = [text for (te, text) in events if te <= t[f] < te + event_show_s]
        event_text.set_text("\n".join(shown))

    def frames():
        """(H, W, 3) uint8 per picked frame: the page's background restored, the moving artists drawn."""
        canvas, page, background = fig.canvas, None, None
        for f, k in zip(picks.tolist(), page_of.tolist()):
            if k != page:
                page = k
                for ax in (ax_side, ax_top):
                    ax.set_xlim(origin_m + k * step_m, origin_m + k * step_m + window_m)
                canvas.draw()
                background = canvas.copy_from_bbox(fig.bbox)
            canvas.restore_region(background)
            draw(f)
            for a in moving:
                fig.draw_artist(a)
            yield np.asarray(canvas.buffer_rgba())[..., :3].copy()

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    try:
        if path.suffix.lower() == ".gif":
            _write_gif(frames(), tmp, fps)
        else:
            _write_mp4(frames(), tmp, fps)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if tmp.exists():
            tmp.unlink()
    return path


__all__ = ["animate_motion"]
