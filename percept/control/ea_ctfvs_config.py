"""EA-CTFVS's controller settings (:class:`EaCtfvsConfig`; the controller is
:mod:`percept.control.ea_ctfvs`)."""
from __future__ import annotations

from dataclasses import dataclass

from percept.control.base import ScriptConfig
from percept.control.ea_ctfvs_fixed import DESCENDS


@dataclass
class EaCtfvsConfig(ScriptConfig):
    """bottleneck: the bottleneck file (``.npz``, one entry per part; hashed into the cell
    fingerprint, as are both checkpoints). detector, siamese: checkpoint files. camera: the
    hand camera's name in the Observation. refiner: an ``obb_refine`` checkpoint, the
    detector's second stage on the full 640 x 480 frame (class, polarity, corners again;
    :class:`~percept.perception.learned.BoxRefiner`; "" = none). coarse: run the coarse stage (False:
    ``end_to_end``). score_threshold: detector score to accept a box. detect_attempts: frames
    tried before giving up. t_threshold (m), r_threshold_deg: Algorithm 2's stop test on the
    predicted offset. max_iterations: servo moves at most. gain: fraction of each predicted
    offset applied (the seed: 1). servo_tilt_gain: fraction of the tilt of each predicted
    rotation (its swing off the tool axis) applied, the turn about the tool axis kept and the
    Siamese pivot moved as predicted (:func:`~percept.control.ea_ctfvs_align.damp_tilt`; 1, the
    seed's, applies the net's rotation as it is; our option: near the bottleneck the net's roll
    and pitch are barely better than predicting zero, and 15 small biased steps tilted the
    hand 3-4.6 deg about the pivot, which the final alignment's turn then takes out; with 0 the
    pivot ended 0.74 instead of 0.47 mm off and the final error was no better, see the README). settle_s: wait after a set-point is reached before the next
    image (s); settle_tol: the measured pose must also be within this (m) of the set-point.
    v_servo, w_servo: speed limits of the coarse and servo moves (m/s, rad/s). threads: torch
    threads of the networks (None: torch's default). polarity_check: after the coarse move,
    test the detector's polarity once: "two_views" (:mod:`~percept.control.ea_ctfvs_polarity`:
    look from the coarse pose and from it turned half a turn about the face normal, keep the
    view whose box-aligned image matches the bottleneck image better); "turned_reference"
    (compare one view with the bottleneck image as it is and turned by 180 deg,
    :func:`~percept.control.ea_ctfvs_coarse.polarity_check`; on rendered views it has not told
    a half-turned D-sub: dsub_a1 at 179 deg gave NCC 0.39 as it is, -0.09 turned); "off". descend: the axis of
    the final move: "taught" (the default: turn about the net's pivot onto the taught
    bottleneck's tool axis, then along it), "tool" (E's z axis as the servo left it) or
    "world" (the seed's world z).
    any_class: take the best-scoring box whatever class the detector names (True, the default)
    or only boxes of the task's class (False, the seed's use). The task names its part, and the
    class is the shipped detector's weakest output (60 % right on its test split; at the
    bottleneck it calls dsub_a3 a dsub_a2 with score 0.60), so by default the class is not
    used to select the box. max_step_mm, max_step_deg: from the third servo iteration on, a
    predicted offset larger than this is taken for a glitch (a box on a distractor or on part
    of the receptacle gives the net a mask it never saw) and only this much of it is applied
    (the image from the same pose would only repeat it). Measured without it: single
    predictions of 5-10 mm late in the loop, one of which moved dsub_a2 1.5 mm off before
    inserting. yaw_refine: after the servo, at most this many yaw-only corrections (0: off;
    our addition): the live image's rotation about the bottleneck box's centre that best
    matches the bottleneck image (:func:`~percept.control.ea_ctfvs_polarity.image_rotation`)
    is turned out about the Siamese pivot's z axis, until it is under 0.1 deg. The net's yaw
    is no better than predicting zero near the bottleneck; a probe with true poses found the
    image rotation 50-70 % of the true yaw, with the right sign. Off by default: with 3 steps
    (dsub_a3 / dsub_a1 at 15 cm, 6 episodes each) dsub_a3 went from 2/6 to 3/6 and its
    successes ended within 0.5 deg, but on dsub_a1 the search jumped between -2.7 and +3 deg
    (still 6/6, ending 0.9-2.2 deg off in yaw). yaw_source: "image" (that rotation search) or
    "box" (the live box's image angle against the stored box's; with the refiner's 0.4-0.7 deg
    boxes). yaw_tol_deg: a measured angle under this ends the refinement (the box's noise is
    about 0.5 deg; a jam needs more than 1.2 deg on dsub_a3). align_refine: after the servo,
    turn onto the taught tool axis about the pivot and then make at most this many looks that
    correct the shift across the axis (refined box centre against the stored one) and the
    turn about it (``align_turn``: "ecc" image alignment, or "box" angle) at once
    (:mod:`percept.control.ea_ctfvs_align`; our addition; 0: off, the yaw stage above runs
    instead); it ends once both are under ``align_tol_mm`` and ``yaw_tol_deg``.
    align_ecc_iterations: ECC's iteration cap in a look (most looks converge in far fewer; in a
    probe of 12 looks a cap of 30 instead of 100 changed one turn by 0.09 deg and cut the
    slowest from 22 to 8 ms). align_stride: the look's face plane is fitted to every
    ``align_stride``-th pixel of the box in each direction (2: a quarter of the points).
    track_box: when the hand has moved at most ``track_max_mm`` / ``track_max_deg`` since the
    last box, the detector looks only in a ``track_window`` (h, w) px window of its 320 x 240
    input centred on that box (its training crops' size), and over the whole frame when it finds
    nothing there (our addition: the whole-frame detector takes 11 ms, half a look's time; the
    refiner then runs as ever). Tracking by the refiner alone, its own output fed back, drifted
    (README, EA-CTFVS timing)."""

    checkpoint_params = ("bottleneck", "detector", "refiner", "siamese")

    bottleneck: str = "demos/ea_ctfvs.npz"
    detector: str = "checkpoints/obb_keypoint.pt"
    refiner: str = ""
    siamese: str = "checkpoints/siamese_ei.pt"
    camera: str = "hand"
    coarse: bool = True
    score_threshold: float = 0.3
    detect_attempts: int = 5
    t_threshold: float = 2e-4
    r_threshold_deg: float = 0.15
    max_iterations: int = 15
    gain: float = 1.0
    servo_tilt_gain: float = 1.0
    settle_s: float = 0.25
    settle_tol: float = 2e-4
    v_servo: float = 0.1
    w_servo: float = 1.0
    threads: int | None = 1
    polarity_check: str = "two_views"
    descend: str = "taught"
    any_class: bool = True
    max_step_mm: float = 3.0
    max_step_deg: float = 3.0
    yaw_refine: int = 0
    yaw_source: str = "image"
    yaw_tol_deg: float = 0.1
    align_refine: int = 0
    align_tol_mm: float = 0.1
    align_turn: str = "ecc"
    align_ecc_iterations: int = 100
    align_stride: int = 1
    track_box: bool = False
    track_max_mm: float = 3.5
    track_max_deg: float = 3.5
    track_window: tuple[int, int] = (128, 160)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.max_iterations < 0 or self.detect_attempts < 1:
            raise ValueError("max_iterations must be >= 0 and detect_attempts >= 1")
        if not 0 < self.gain <= 1:
            raise ValueError(f"gain must be in (0, 1], got {self.gain}")
        if not 0 <= self.servo_tilt_gain <= 1:
            raise ValueError(f"servo_tilt_gain must be in [0, 1], got {self.servo_tilt_gain}")
        if self.polarity_check not in ("two_views", "turned_reference", "off"):
            raise ValueError(f"polarity_check must be 'two_views', 'turned_reference' or 'off', got {self.polarity_check!r}")
        if self.align_ecc_iterations < 1 or self.align_stride < 1:
            raise ValueError("align_ecc_iterations and align_stride must be >= 1")
        if self.align_turn not in ("ecc", "box"):
            raise ValueError(f"align_turn must be 'ecc' or 'box', got {self.align_turn!r}")
        if self.yaw_source not in ("image", "box"):
            raise ValueError(f"yaw_source must be 'image' or 'box', got {self.yaw_source!r}")
        if self.descend not in DESCENDS:
            raise ValueError(f"descend must be one of {DESCENDS}, got {self.descend!r}")


__all__ = ["EaCtfvsConfig"]
