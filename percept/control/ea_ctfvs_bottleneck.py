"""The EA-CTFVS bottleneck file: what the one-time capture leaves for the controller.

One ``.npz`` holds an entry per part (keys ``<part>/<field>``), written by
``python -m percept.eval.ea_ctfvs_capture`` and read by the controller with
:func:`load_bottleneck`:

* ``rgb`` (H, W, 3) uint8: the bottleneck image of the hand camera (640 x 480, ``d435_wrist``);
* ``corners`` (4, 2) float64 px: the detector's box in it (the OBB mask of the M_ei input and
  the window of a crop model);
* ``T_KE`` (4, 4): the bottleneck end-effector pose in the keypoint frame K that the coarse
  pipeline measured on that image (:mod:`percept.control.ea_ctfvs_coarse`);
* ``T_BE`` (4, 4): the bottleneck end-effector pose of the capture (world; for reference only,
  the controller never reads it: the receptacle stands elsewhere in every episode);
* ``T_KH`` (4, 4): the receptacle frame H in K at the capture (from the true receptacle pose:
  the ``icp_kpts`` baseline's initial guess ``T_BH = T_BK T_KH``);
* ``height`` () m: the bottleneck height above the seated pose (the insertion move);
* ``info`` (): a JSON string (camera preset, the checkpoints' sha256, the capture's command).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

FIELDS = ("rgb", "corners", "T_KE", "T_BE", "height", "info")
OPTIONAL = ("T_KH",)


@dataclass
class Bottleneck:
    """One part's entry (see the module text); ``info`` is the decoded JSON."""

    part: str
    rgb: np.ndarray
    corners: np.ndarray
    T_KE: np.ndarray
    T_BE: np.ndarray
    height: float
    info: dict = field(default_factory=dict)
    T_KH: np.ndarray | None = None

    @property
    def camera_preset(self) -> str:
        return str(self.info.get("camera_preset", "d435_wrist"))


def load_bottleneck(path: str | Path, part: str) -> Bottleneck:
    """The entry of ``part`` in the bottleneck file; a missing file or part is a clear error."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"bottleneck file {str(p)!r} does not exist; make it with "
                                f"python -m percept.eval.ea_ctfvs_capture task={part} out={p}")
    try:
        with np.load(p, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except Exception as exc:  # noqa: BLE001 - any unreadable file
        raise ValueError(f"{p}: not a readable bottleneck file ({type(exc).__name__}: {exc})") from exc
    parts = sorted({k.split("/", 1)[0] for k in data})
    if part not in parts:
        raise KeyError(f"{p}: no bottleneck of part {part!r} (parts: {parts}); capture it with "
                       f"python -m percept.eval.ea_ctfvs_capture task={part} out={p}")
    missing = [f for f in FIELDS if f"{part}/{f}" not in data]
    if missing:
        raise ValueError(f"{p}: entry {part!r} lacks {missing}")
    g = {f: data[f"{part}/{f}"] for f in FIELDS}
    T_KH = data.get(f"{part}/T_KH")
    return Bottleneck(part, g["rgb"].astype(np.uint8), g["corners"].astype(float), g["T_KE"].astype(float),
                      g["T_BE"].astype(float), float(g["height"]), json.loads(str(g["info"])),
                      None if T_KH is None else T_KH.astype(float))


def save_bottleneck(path: str | Path, bn: Bottleneck) -> Path:
    """Add or replace ``bn``'s entry in the file (other parts are kept); compressed npz."""
    p = Path(path)
    data: dict[str, np.ndarray] = {}
    if p.is_file():
        with np.load(p, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files if not k.startswith(f"{bn.part}/")}
    vals = {"rgb": np.asarray(bn.rgb, np.uint8), "corners": np.asarray(bn.corners, float),
            "T_KE": np.asarray(bn.T_KE, float), "T_BE": np.asarray(bn.T_BE, float),
            "height": np.asarray(float(bn.height)), "info": np.asarray(json.dumps(bn.info, sort_keys=True))}
    if bn.T_KH is not None:
        vals["T_KH"] = np.asarray(bn.T_KH, float)
    data.update({f"{bn.part}/{k}": v for k, v in vals.items()})
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(p.name + ".tmp.npz")
    np.savez_compressed(tmp, **data)
    tmp.replace(p)
    return p


__all__ = ["Bottleneck", "load_bottleneck", "save_bottleneck"]
