"""Photometric and crop augmentation of dataset views, like A2C-VN's, in a few opencv calls.

A2C-VN augmented each image by a random crop of 0-10 % per side (resized back), contrast
0.75-1.5, brightness multiply 0.8-1.2 (sometimes per channel) and Gaussian noise of standard
deviation up to 0.01 * 255; depth got the crop and a multiply. Here the image and its depth
share one crop, so depth stays aligned with the RGB it is a target for.

Everything random comes from the caller's generator (the environment's ``np_random``); the
noise fields are drawn once from a fixed seed and only their choice and offset are random, which
keeps the per-step cost at a window lookup instead of ~20,000 Gaussian draws.
"""

from __future__ import annotations

import dataclasses
import functools

import cv2
import numpy as np

_NOISE_LEVELS = 16
_NOISE_MARGIN = 8
"""Noise fields are this many pixels larger than the image, so a random window varies them."""


@dataclasses.dataclass(frozen=True)
class AugmentationConfig:
    """Ranges of the random augmentation (defaults: A2C-VN's)."""

    max_crop: float = 0.10
    """Largest fraction cut from each side before resizing back."""
    contrast: tuple[float, float] = (0.75, 1.5)
    """Contrast factor about mid-grey 128."""
    brightness: tuple[float, float] = (0.8, 1.2)
    per_channel_brightness_probability: float = 0.5
    """Chance that each colour channel gets its own brightness factor."""
    max_noise_std: float = 0.01 * 255
    depth_multiply: tuple[float, float] = (0.9, 1.1)
    """Depth scale factor (A2C-VN multiplied depth too; the range is not published)."""

    def __post_init__(self) -> None:
        problems = []
        if not (isinstance(self.max_crop, (int, float)) and 0.0 <= self.max_crop < 0.5):
            problems.append(f"max_crop must be a fraction in [0, 0.5) (two sides are cut), got {self.max_crop!r}")
        for name in ("contrast", "brightness", "depth_multiply"):
            low_high = getattr(self, name)
            if not (isinstance(low_high, tuple) and len(low_high) == 2
                    and all(isinstance(v, (int, float)) for v in low_high) and 0.0 < low_high[0] <= low_high[1]):
                problems.append(f"{name} must be a pair (low, high) of factors with 0 < low <= high, got {low_high!r}")
        if not (isinstance(self.per_channel_brightness_probability, (int, float))
                and 0.0 <= self.per_channel_brightness_probability <= 1.0):
            problems.append("per_channel_brightness_probability must be in [0, 1], got "
                            f"{self.per_channel_brightness_probability!r}")
        if not (isinstance(self.max_noise_std, (int, float)) and 0.0 <= self.max_noise_std <= 255.0):
            problems.append(f"max_noise_std must be in [0, 255] (pixel levels), got {self.max_noise_std!r}")
        if problems:
            raise ValueError("Bad augmentation ranges: " + "; ".join(problems) + ".")

    def changes(self) -> dict[str, object]:
        """The fields whose ranges differ from A2C-VN's (the defaults), by name."""
        default = type(self)()
        return {field.name: getattr(self, field.name) for field in dataclasses.fields(self)
                if getattr(self, field.name) != getattr(default, field.name)}

    @classmethod
    def from_fields(cls, fields: dict) -> AugmentationConfig:
        """The config of a dict of some of its fields (the rest keep A2C-VN's); ranges may be lists,
        as JSON and YAML give them (``{"max_crop": 0.05, "contrast": [0.9, 1.1]}``)."""
        names = [field.name for field in dataclasses.fields(cls)]
        unknown = sorted(set(fields) - set(names))
        if unknown:
            raise ValueError(f"Unknown augmentation field(s) {unknown}; the fields are {names}.")
        return cls(**{name: tuple(value) if isinstance(value, list) else value for name, value in fields.items()})


@functools.lru_cache(maxsize=8)
def _noise_fields(height: int, width: int, max_std: float) -> tuple[np.ndarray, np.ndarray]:
    """Positive and negative parts, (L, H+m, W+m, 3) uint8 each, of L rounded Gaussian fields
    with standard deviations evenly spread over [0, max_std].

    Split in two so that adding noise is two saturating uint8 operations (mixed-type adds are
    several times slower in opencv).
    """
    rng = np.random.default_rng(0)
    shape = (_NOISE_LEVELS, height + _NOISE_MARGIN, width + _NOISE_MARGIN, 3)
    stds = np.linspace(0.0, max_std, _NOISE_LEVELS).reshape(-1, 1, 1, 1)
    noise = np.rint(rng.standard_normal(shape) * stds).clip(-255, 255)
    return np.maximum(noise, 0).astype(np.uint8), np.maximum(-noise, 0).astype(np.uint8)


class Augmenter:
    """Random augmentation of (image, depth) pairs of one size.

    :param height: image height H in pixels.
    :param width: image width W in pixels.
    """

    def __init__(self, height: int, width: int, config: AugmentationConfig = AugmentationConfig()):
        self.height, self.width, self.config = height, width, config
        self._noise_plus, self._noise_minus = _noise_fields(height, width, config.max_noise_std)
        # Filled in place every call: building small numpy arrays costs more than the opencv work.
        self._crop = np.zeros((2, 3))
        self._colour = np.zeros((3, 4))

    def __call__(
        self, image: np.ndarray, depth: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        """Augment one view.

        :param image: (H, W, 3) uint8 RGB.
        :param depth: (H, W) float32 metres.
        :returns: (H, W, 3) uint8 and (H, W) float32, new arrays.
        """
        c = self.config
        h, w = self.height, self.width
        # Every draw of this call at once: one generator call is the cheapest.
        left, right, top, bottom, contrast, per_channel, *brightness, level, dy, dx, depth_factor = rng.random(13).tolist()

        scale_x = 1.0 - (left + right) * c.max_crop
        scale_y = 1.0 - (top + bottom) * c.max_crop
        # Output pixel centre i + 0.5 samples the crop at left*w + (i + 0.5)*scale_x - 0.5.
        crop = self._crop
        crop[0, 0], crop[0, 2] = scale_x, left * c.max_crop * w + 0.5 * scale_x - 0.5
        crop[1, 1], crop[1, 2] = scale_y, top * c.max_crop * h + 0.5 * scale_y - 0.5
        flags = cv2.WARP_INVERSE_MAP
        image = cv2.warpAffine(image, crop, (w, h), flags=flags | cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        depth = cv2.warpAffine(depth, crop, (w, h), flags=flags | cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)

        contrast = c.contrast[0] + contrast * (c.contrast[1] - c.contrast[0])
        if per_channel >= c.per_channel_brightness_probability:
            brightness = brightness[:1] * 3
        low, high = c.brightness
        # ((v - 128) * contrast + 128) * brightness per channel, as one 3x4 colour transform.
        colour = self._colour
        for channel, factor in enumerate(brightness):
            factor = low + factor * (high - low)
            colour[channel, channel] = contrast * factor
            colour[channel, 3] = 128.0 * factor * (1.0 - contrast)
        image = cv2.transform(image, colour)

        row, column = int(dy * (_NOISE_MARGIN + 1)), int(dx * (_NOISE_MARGIN + 1))
        window = (int(level * _NOISE_LEVELS), slice(row, row + h), slice(column, column + w))
        image = cv2.subtract(cv2.add(image, self._noise_plus[window]), self._noise_minus[window])

        low, high = c.depth_multiply
        depth *= low + depth_factor * (high - low)
        return image, depth
