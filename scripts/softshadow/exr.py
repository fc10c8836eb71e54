"""HDR images as OpenEXR files with their parameters in the header."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

META_KEY = "artMeta"  # JSON of the render's parameters


def write_exr(path, image, meta: dict | None = None) -> Path:
    """Write an (H, W, 3) float image as a ZIP-compressed RGB EXR; ``meta`` (JSON-able)
    goes into the header as the string attribute ``artMeta``."""
    import OpenEXR
    img = np.ascontiguousarray(np.asarray(image, dtype=np.float32))
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"image must have shape (H, W, 3), got {img.shape}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
              META_KEY: json.dumps(meta or {}, sort_keys=True)}
    # atomic: a reader (or a later run, after a kill mid-write) sees the old file or the new one
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp.exr")
    try:
        with OpenEXR.File(header, {"RGB": img}) as f:
            f.write(str(tmp))
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def read_exr(path):
    """``(image (H, W, 3) float32, meta dict)`` of a file written by :func:`write_exr`."""
    import OpenEXR
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no EXR file at {path}")
    with OpenEXR.File(str(path)) as f:
        meta = f.header().get(META_KEY)  # read inside: the header does not outlive the file
        meta = str(meta) if meta is not None else None
        ch = f.channels()
        if "RGB" in ch:
            img = np.array(ch["RGB"].pixels, dtype=np.float32)
        else:
            img = np.stack([np.array(ch[c].pixels, dtype=np.float32) for c in "RGB"], -1)
    return img, (json.loads(meta) if meta else {})
