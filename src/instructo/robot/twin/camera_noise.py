"""A camera model for the twin: each rendered frame degraded as a RealSense D415 or D435 would take it.

    exact render (color, depth) --stereo shadow: background one imager cannot see--> holes
        --depth edges: pixels dropped, or reading between the two surfaces (flying pixels)-->
        --noise N(0, z^2 subpixel / (f b)) per pixel, 1 mm units, random holes--> depth
        --white balance (per seed), exposure (per frame), shot + read noise--> color

``NOISE_MODELS`` names the models a scene's ``camera: {noise: ...}`` (or ``TwinConfig.camera_noise``)
may ask for; ``none`` (the default) leaves the frames exact. ``NoisyCamera`` degrades frame k with
NumPy's generator seeded by (seed, k), so a scene's frames are reproducible: the same seed gives the
same sequence of frames, on any machine. Each frame carries ``depth_std``, the formula's RMS at each
pixel, as a real camera's driver node would attach it from the camera's model (the estimator's
tolerances follow from it).

The depth is referenced to the left imager (as the D400's is); the right one sits ``baseline`` along
the camera's +x. A pixel of disparity d = f b / z appears d pixels to the left in the right image; it
has no match when a nearer surface to its right covers that spot there (the occlusion shadow left of
every object, as wide as the two depths' disparity difference) or when it falls off the right image
(the invalid band at the image's left edge).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from instructo.perception import RgbdFrame
from instructo.perception.depth_noise import StereoDepthNoise

__all__ = ["CAMERA_NOISE", "NOISE_MODELS", "CameraNoise", "NoisyCamera", "degrade"]


@dataclass(frozen=True)
class CameraNoise:
    """The parameters of one camera model (SI units; colours in 8-bit digital numbers, DN).

    Sources of the numbers:

    - ``baseline``: Intel RealSense D400 Series Product Family Datasheet (rev. 0.18+, table "Stereo
      module properties"): D415 55 mm, D435 50 mm.
    - ``subpixel``: 0.08 px RMS, the "typical" figure of Grunnet-Jepsen, Sweetser, Woodfill,
      "Best-Known-Methods for Tuning Intel RealSense D400 Depth Cameras for Best Performance"
      (Intel white paper, 2018), section on depth RMS error, whose formula
      RMS = z^2 * subpixel / (f * baseline) this model uses with f from the twin camera's
      intrinsics (579 px at 640 x 480 and 45 degrees vertical field of view).
    - ``depth_unit``: librealsense's default depth units, 0.001 m (1 mm) per count.
    - ``random_holes``: the datasheet's fill-rate target (>= 99 % valid pixels on a flat wall within
      80 % of the field of view): 0.5 % (D415) and 1 % (D435, wider field of view, weaker pattern
      per degree) of pixels without a reading, chosen within it.
    - ``edge_holes``, ``flying``: no datasheet figure; chosen so that, as seen on D400 depth images,
      about a third of the pixels along a depth edge have no reading and a third read between the two
      surfaces (the stereo matcher's window straddles the edge); the D435's a little worse.
    - ``edge_step``: a jump of more than this between neighbouring pixels is a depth edge (2 cm:
      well above the noise of neighbours at 1.5 m, well below a brick's height).
    - colour: both cameras' RGB module is the same OmniVision OV2740 (datasheet); white balance
      within a few percent per channel, exposure jitter of 1-2 % between frames, read noise about
      2 DN and shot noise variance 0.15 DN per DN (about 4.5 DN at mid-grey) are typical of such a
      sensor in indoor light, not measured values of this one.
    """

    name: str
    baseline: float  # m between the two imagers
    subpixel: float  # px RMS of the disparity
    depth_unit: float = 0.001  # m per depth count: readings are rounded to it
    random_holes: float = 0.005  # fraction of pixels without a reading, anywhere
    edge_holes: float = 0.33  # probability that a pixel along a depth edge has no reading ...
    flying: float = 0.33  # ... or reads a depth between its surface and the other one
    edge_step: float = 0.02  # m between neighbouring pixels: a depth edge
    white_balance: float = 0.03  # per channel gain 1 + N(0, this), fixed for a seed (the camera's)
    exposure: float = 0.015  # overall gain 1 + N(0, this), drawn per frame
    read_noise: float = 2.0  # DN RMS
    shot_noise: float = 0.15  # DN^2 of variance per DN of signal

    @property
    def depth(self) -> StereoDepthNoise:
        """The depth error model alone: what the estimator needs to know of the camera."""
        return StereoDepthNoise(self.baseline, self.subpixel)


#: The camera models by name (``none``: exact frames).
CAMERA_NOISE: dict[str, CameraNoise] = {
    "d415": CameraNoise("d415", baseline=0.055, subpixel=0.08),
    "d435": CameraNoise("d435", baseline=0.050, subpixel=0.08, random_holes=0.01, edge_holes=0.4, flying=0.4),
}

#: What a scene's ``camera: {noise: ...}`` and ``TwinConfig.camera_noise`` accept.
NOISE_MODELS: tuple[str, ...] = ("none", *CAMERA_NOISE)

_NEIGHBOURS = np.ones((3, 3), np.uint8)


class NoisyCamera:
    """Degrades the twin's frames with ``noise``: frame k (counted from 0 since the twin was built) from the
    generator seeded by (``seed``, k). Not thread-safe: the twin's simulation thread owns it."""

    def __init__(self, noise: CameraNoise, seed: int = 0) -> None:
        self.noise = noise
        self.seed = int(seed)
        self.frames = 0  # frames degraded so far
        gains = np.random.default_rng([self.seed, 2**32 - 1]).normal(1.0, noise.white_balance, 3)
        self.white_balance = gains.astype(np.float32)  # the camera's own, the same for every frame

    def degrade(self, frame: RgbdFrame) -> RgbdFrame:
        """The next frame as this camera would take ``frame`` (an exact render)."""
        rng = np.random.default_rng([self.seed, self.frames])
        self.frames += 1
        return degrade(frame, self.noise, rng, self.white_balance)


def degrade(frame: RgbdFrame, noise: CameraNoise, rng: np.random.Generator, white_balance: np.ndarray) -> RgbdFrame:
    """``frame`` (exact depth: inf or 0 where nothing is in range) as camera ``noise`` takes it, drawing from
    ``rng``; ``white_balance``: the three channel gains."""
    k = frame.intrinsics
    f32 = np.float32
    exact = np.where(np.isfinite(frame.depth) & (frame.depth > 0), frame.depth, f32(np.inf)).astype(f32)
    reading = np.isfinite(exact) & ~_stereo_shadow(exact, k.fx * noise.baseline)
    z = np.where(reading, exact, f32(0.0))
    # depth edges: a neighbour more than edge_step nearer or farther
    near = cv2.erode(np.where(reading, exact, f32(1e6)), _NEIGHBOURS)
    far = cv2.dilate(z, _NEIGHBOURS)
    to_near, to_far = z - near, far - z
    edge = reading & (np.maximum(to_near, to_far) > noise.edge_step)
    draw = rng.random(z.shape, dtype=f32)
    reading &= ~(edge & (draw < noise.edge_holes)) & (rng.random(z.shape, dtype=f32) >= noise.random_holes)
    flying = edge & (draw >= noise.edge_holes) & (draw < noise.edge_holes + noise.flying)
    mix = (draw - f32(noise.edge_holes)) / f32(max(noise.flying, 1e-9))  # uniform 0..1 over the flying ones
    z = np.where(flying, z + mix * (np.where(to_far > to_near, far, near) - z), z)
    z = z + noise.depth.std(z, k.fx).astype(f32) * rng.standard_normal(z.shape, dtype=f32)
    z = np.rint(z / f32(noise.depth_unit)) * f32(noise.depth_unit)
    reading &= z > 0
    depth = np.where(reading, z, f32(0.0))
    depth_std = np.where(reading, noise.depth.std(depth, k.fx), 0.0).astype(f32)
    gain = white_balance * f32(1.0 + noise.exposure * rng.standard_normal())
    signal = frame.color.astype(f32) * gain.astype(f32)
    spread = np.sqrt(f32(noise.shot_noise) * signal + f32(noise.read_noise**2))
    color = np.clip(np.rint(signal + spread * rng.standard_normal(signal.shape, dtype=f32)), 0, 255)
    return RgbdFrame(color.astype(np.uint8), depth, k, frame.X_WC, frame.time, depth_std)


def _stereo_shadow(depth: np.ndarray, f_times_b: float) -> np.ndarray:
    """H x W bool: pixels the right imager cannot see (a nearer surface to their right covers them there, or
    they fall off its image), for depth ``depth`` (inf: nothing) and f x baseline (px m)."""
    u = np.arange(depth.shape[1], dtype=np.float32)
    with np.errstate(divide="ignore"):
        disparity = np.where(np.isfinite(depth), f_times_b / depth, 0.0).astype(np.float32)
    right = u[None, :] - disparity  # where each pixel appears in the right image
    # the least right-image column of any pixel to the right: a pixel is covered if that is left of its own
    after = np.minimum.accumulate(right[:, ::-1], axis=1)[:, ::-1]
    covered = np.full(depth.shape, False)
    covered[:, :-1] = after[:, 1:] < right[:, :-1] - 1e-3
    return np.asarray((covered | (right < 0)) & np.isfinite(depth))
