"""``explicit-learned``: the explicit-lsd planner on a learned landing-site detector's mask.

:class:`~safeland.agents.explicit_lsd.ExplicitLSDAgent` plans on the ground-truth safe mask of
its view, an upper reference no deployed MAV has. This agent gives the same planner the mask
predicted from the camera image and altitude by a
:class:`~safeland.train.segmenter.SafeGroundNet` (``safeland train-segmenter``): the fair form
of the thesis's "explicit" alternative (thesis 1.2), with the same inputs as a learned policy
and no ground truth at test time.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from safeland.agents.explicit_lsd import ExplicitLSDAgent
from safeland.config import CameraConfig, EnvConfig, MotionConfig

__all__ = ["ExplicitLearnedAgent", "SAFE_LEVEL"]

SAFE_LEVEL = 0.7
"""The detector's predicted safe fraction from which a cell counts as safe ground.

A detector's probabilities are no safe fractions on ground unlike its training: the shipped
one rates real safe ground in sun at 0.45 on average and real tree crowns in sun at 0.32, so
a cell at 0.5 is one it hardly tells apart. With the planner's patience bounded a stricter
level costs no timeouts (once patience runs out the level relaxes to the best ground in
view). On the shipped detector, levels 0.6-0.8 land more of the families' validation seeds
(2000-2049, 300 episodes) than 0.5's 254: 267, 263, 261 (0.3: 245, 0.9: 256). 0.7 is that
plateau's middle; the real orthophotos, on which no detector trained, decided between it and
0.6 (436 against 408 of 550; README, "A stricter safe level"). Until this constant the level
was 0.5."""


class ExplicitLearnedAgent(ExplicitLSDAgent):
    """Plan like explicit-lsd on the detector's predicted safe probability per 4 x 4-pixel
    cell (a cell counts as safe at probability >= ``safe_level``, :data:`SAFE_LEVEL` by
    default), with its bounded patience
    (:class:`~safeland.agents.explicit_lsd.ExplicitLSDAgent`): what keeps a detector that
    rates unfamiliar ground low from searching until the time limit."""

    name = "explicit-learned"
    needs_safe_mask = False

    def __init__(
        self,
        segmenter: str | Path,
        camera: CameraConfig | None = None,
        motion: MotionConfig | None = None,
        safe_level: float = SAFE_LEVEL,
        seed: int | None = None,
        patience: int | None = 60,
        relax_per_step: float = 0.05,
        min_level: float = 0.05,
    ):
        super().__init__(camera=camera, motion=motion, safe_level=safe_level, seed=seed,
                         patience=patience, relax_per_step=relax_per_step,
                         min_level=min_level)  # fmt: skip
        from safeland.agents.detector import camera_note, file_sha256, load_segmenter

        self.segmenter_path = str(segmenter)
        self.net, self.meta = load_segmenter(segmenter)
        self.sha256 = file_sha256(segmenter)
        """SHA-256 of the segmenter file, recorded by an evaluation."""
        cam = self.camera
        note = camera_note(self.meta, cam)
        if note is not None:
            warnings.warn(f"explicit-learned {self.segmenter_path}: {note}", stacklevel=2)
        if cam.width % 4 or cam.height % 4:
            raise ValueError(
                f"explicit-learned needs camera width and height divisible by 4, got "
                f"{cam.width} x {cam.height}"
            )

    @classmethod
    def from_file(
        cls, segmenter: str | Path, config: EnvConfig, seed: int | None = None
    ) -> ExplicitLearnedAgent:
        return cls(segmenter, camera=config.camera, motion=config.motion, seed=seed)

    def predicted_safe(self, observation) -> np.ndarray:
        """The detector's safe probability per cell ``(N, H/4, W/4)`` of a batched
        observation's images and altitudes."""
        image = np.asarray(observation["image"])
        altitude = np.asarray(observation["altitude"], dtype=np.float32).reshape(len(image))
        return self.net.predict_safe(image, altitude)

    def safe_map(self, observation) -> np.ndarray:
        """The planner's map: :meth:`predicted_safe`."""
        return self.predicted_safe(observation)

    def act_on_prediction(self, observation, predicted: np.ndarray) -> np.ndarray:
        """The lattice actions of a batched observation, planned on ``predicted``
        (:meth:`predicted_safe` of it) at ``safe_level``."""
        return self.plan_actions(observation, len(predicted), predicted, self.safe_level)[0]
