"""Writes ``sky.pfm``, the environment map of ``envmap_sun.xml`` (deterministic: the committed
file is what this script writes, which ``tests/test_corpus.py`` checks): a blue-to-white sky
gradient with a small bright sun (2.5 degrees in radius, 60 degrees above the horizon),
128 x 64 texels in latitude-longitude order."""
from pathlib import Path

import numpy as np

W, H = 128, 64
SUN = (np.radians(35.0), np.radians(30.0))   # azimuth, polar angle from the zenith
SUN_RADIUS, SUN_RADIANCE, SKY = np.radians(2.5), 1500.0, 0.1


def sky() -> np.ndarray:
    """(H, W, 3) float32 radiance."""
    theta = (np.arange(H) + 0.5) / H * np.pi          # polar angle (row 0: zenith)
    phi = (np.arange(W) + 0.5) / W * 2 * np.pi
    t, p = np.meshgrid(theta, phi, indexing="ij")
    d = np.stack([np.sin(t) * np.cos(p), np.cos(t), np.sin(t) * np.sin(p)], -1)
    s = np.array([np.sin(SUN[1]) * np.cos(SUN[0]), np.cos(SUN[1]), np.sin(SUN[1]) * np.sin(SUN[0])])
    up = np.clip(np.cos(t), 0, 1)[..., None]
    img = SKY * ((1 - up) * np.array([0.9, 0.9, 1.0]) + up * np.array([0.25, 0.45, 0.9]))
    img = np.where(np.cos(t)[..., None] < 0, SKY * np.array([0.05, 0.05, 0.05]), img)   # dark ground
    sun = np.arccos(np.clip(d @ s, -1, 1)) < SUN_RADIUS
    img[sun] = SUN_RADIANCE * np.array([1.0, 0.95, 0.85])
    return img.astype(np.float32)


def write_pfm(path: Path, img: np.ndarray) -> None:
    """Little-endian colour PFM (rows bottom to top)."""
    h, w, _ = img.shape
    with open(path, "wb") as f:
        f.write(f"PF\n{w} {h}\n-1.0\n".encode())
        f.write(np.ascontiguousarray(img[::-1], dtype="<f4").tobytes())


if __name__ == "__main__":
    write_pfm(Path(__file__).with_name("sky.pfm"), sky())
