"""Insert-One's visual alignment: the demonstration file and the feedback law (eqs. 1-8).

Notation as in docs/conventions.md: ``T_AB`` maps frame B into frame A; B: world (robot
base), C: the major camera's optical frame, E: end-effector (TCP), O: object. Metres, radians.

* :func:`pose_dist` is eq. 1, with the rotation term taken as the rotation angle (rad): the
  paper's printed ``(tr(R_A R_B^T) - 1) / 2`` is the cosine of that angle, 1 at equality,
  which cannot be the distance it means (e_c, eq. 4, must fall to epsilon).
* :func:`direct_target` is eq. 5 (with T_EO from eq. 2, ``T_EO = T_CE^-1 T_CO``; the paper
  prints the product the other way round), the "Direct Control" set-point.
* :func:`feedback_target` is eqs. 6-8: rotation scaled by ``K_R`` on SO(3), translation
  by ``K_t``, both mapped from the camera into the world by the believed ``R_BC``.

A demonstration (:class:`Demo`) holds what one RGB-D frame of the object held at the
pre-insertion pose gave the tracker (``T_CO_p``) and the end-effector pose in the same
camera (``T_CE_p``), plus the height of the object above the receptacle surface the
demonstrator held it at (``clearance_m``). Files are JSON, one entry per part name, written
by :mod:`percept.eval.insert_one_demo`.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from percept.geometry.se3 import inv_pose, pose_error
from percept.geometry.so3 import phi_scale


def pose_dist(T_A: np.ndarray, T_B: np.ndarray) -> float:
    """Eq. 1 read as meant: rotation angle between the two (rad) plus translation distance (m)
    (:func:`percept.geometry.se3.pose_distance` is the printed formula).

    >>> from percept.geometry.se3 import make_pose
    >>> round(pose_dist(np.eye(4), make_pose(t=[0.003, 0.0, 0.0])), 12)
    0.003
    """
    d, a = pose_error(T_A, T_B)
    return a + d


def direct_target(T_BC: np.ndarray, T_CO_p: np.ndarray, T_CO: np.ndarray, T_BE: np.ndarray) -> np.ndarray:
    """Eq. 5: T_BE_p = T_BC T_CO_p T_EO^-1 with T_EO = T_CE^-1 T_CO and T_CE = T_BC^-1 T_BE
    (the in-hand pose from the tracked object and the measured end-effector)."""
    T_EO = inv_pose(inv_pose(T_BC) @ T_BE) @ T_CO
    return T_BC @ T_CO_p @ inv_pose(T_EO)


def feedback_target(T_BC: np.ndarray, T_CO_p: np.ndarray, T_CO: np.ndarray, T_BE: np.ndarray,
                    K_t: float = 1.0, K_R: float = 0.3) -> np.ndarray:
    """Eqs. 6-7: the next reference end-effector pose T_BE_r[t+1] (world)."""
    R_BC = T_BC[:3, :3]
    out = np.eye(4)
    out[:3, :3] = phi_scale(R_BC @ T_CO_p[:3, :3] @ T_CO[:3, :3].T @ R_BC.T, K_R) @ T_BE[:3, :3]
    out[:3, 3] = K_t * (R_BC @ (T_CO_p[:3, 3] - T_CO[:3, 3])) + T_BE[:3, 3]
    return out


@dataclass
class Demo:
    """One task's demonstration. camera: the (world) camera the frame came from. T_CO_p,
    T_CE_p: (4, 4) tracked object pose and end-effector pose in that camera's frame.
    clearance_m: height of the object above the receptacle surface in the demonstration
    (what the demonstrator set; the search stage's surface estimate). T_BE_p: (4, 4) the
    end-effector pose the robot measured (kinematics, world) at the demo. score: the
    tracker's score on the demo frame."""

    part: str
    camera: str
    T_CO_p: np.ndarray
    T_CE_p: np.ndarray
    clearance_m: float
    T_BE_p: np.ndarray
    score: float = 1.0

    @property
    def T_EO_p(self) -> np.ndarray:
        """The demonstrated in-hand pose (eq. 2: T_CE_p^-1 T_CO_p)."""
        return inv_pose(self.T_CE_p) @ self.T_CO_p

    def to_json(self) -> dict:
        return {"part": self.part, "camera": self.camera, "T_CO_p": np.asarray(self.T_CO_p).tolist(),
                "T_CE_p": np.asarray(self.T_CE_p).tolist(), "clearance_m": float(self.clearance_m),
                "T_BE_p": np.asarray(self.T_BE_p).tolist(), "score": float(self.score)}

    @classmethod
    def from_json(cls, d: dict) -> "Demo":
        keys = {"part", "camera", "T_CO_p", "T_CE_p", "clearance_m", "T_BE_p", "score"}
        unknown = set(d) - keys
        if unknown:
            raise ValueError(f"demo entry: unknown key(s) {sorted(unknown)}; valid: {sorted(keys)}")
        return cls(d["part"], d["camera"], np.array(d["T_CO_p"], float), np.array(d["T_CE_p"], float),
                   float(d["clearance_m"]), np.array(d["T_BE_p"], float), float(d.get("score", 1.0)))

    def insertion_axis(self) -> np.ndarray:
        """(3,) unit vector, world: the direction the part goes *out* of the receptacle, as the
        demonstration held it (its z axis, R_BE_p R_EO_p e_z). The demonstrator held the part
        in line with the opening, and the robot measured its own T_BE_p, so this needs no
        camera calibration: with T_BC wrong by 8 deg, a hole axis located through the camera
        would tilt a 10 mm push by 1.4 mm."""
        a = self.T_BE_p[:3, :3] @ self.T_EO_p[:3, 2]
        return a / np.linalg.norm(a)

    def predicted_T_CE(self, T_BE: np.ndarray) -> np.ndarray:
        """Where the end-effector at ``T_BE`` (measured, world) appears in the demo's camera:
        T_CE_p T_BE_p^-1 T_BE, from the robot's own motion since the demo (the camera and
        the base have not moved), never from the believed calibration."""
        return self.T_CE_p @ inv_pose(self.T_BE_p) @ T_BE

    def T_BC_demo(self) -> np.ndarray:
        """The demo camera's pose in the robot's base frame as the demonstration fixed it,
        T_BE_p T_CE_p^-1: the robot measured T_BE_p and the camera saw the hand at T_CE_p at
        the same instant, so (camera and base unmoved since) it places what the camera sees
        in the frame the robot is commanded in, whatever the believed T_BC. Eq. 3 needs this
        to centre the fingers on a part found on the table: through a T_BC wrong by
        1 mm / 0.1 deg (Table I's cell) the grasp of a gear missed its centre by 3.3 mm."""
        return self.T_BE_p @ inv_pose(self.T_CE_p)

    def predicted_T_CO(self, T_BE: np.ndarray) -> np.ndarray:
        """Where the object should appear in the camera with the end-effector at ``T_BE``
        (measured, world) if it sits in the hand as demonstrated: T_CE_p (T_BE_p^-1 T_BE)
        T_EO_p. Uses only the robot's own motion since the demo, never the calibration:
        the camera and the robot base have not moved, however wrong the belief about T_BC."""
        return self.predicted_T_CE(T_BE) @ self.T_EO_p


def load_demo(path: str | Path, part: str) -> Demo:
    """The demonstration of ``part`` in the demo file ``path``; a missing entry is a KeyError
    saying how to record it."""
    data = json.loads(Path(path).read_text())
    if part not in data:
        raise KeyError(f"demo file {str(path)!r} has no demonstration for part {part!r} (has {sorted(data)}); "
                       f"record one: python -m percept.eval.insert_one_demo task={part} out={path}")
    return Demo.from_json(data[part])


def save_demo(path: str | Path, demo: Demo) -> None:
    """Add (or replace) ``demo``'s entry in the file ``path`` (created if missing)."""
    p = Path(path)
    data = json.loads(p.read_text()) if p.is_file() else {}
    data[demo.part] = demo.to_json()
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
