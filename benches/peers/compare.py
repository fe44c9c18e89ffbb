"""Image agreement between two renderers' pictures of the same case.

Both images are linear 8-bit RGB (VTK's framebuffer as it is; lumivox's linear
EXR rounded to 8 bits), so no transfer curve sits between them. The difference
is taken over the pixels that are not black in either image: the empty
background would otherwise dilute it by how much of the frame the volume
happens to cover. A pixel counts as black when no channel exceeds 1 of 255,
which keeps last-bit rounding in the background out.
"""
import numpy as np
from PIL import Image

BLACK_MAX = 1  # 8-bit level at or below which a channel counts as black


def load_png(path):
    return np.asarray(Image.open(path).convert("RGB"), np.uint8)


def save_png(rgb8, path):
    Image.fromarray(np.ascontiguousarray(rgb8)).save(path)


def difference(a, b):
    """RMSE (on values in [0, 1]) and PSNR (dB) of image a against image b over
    the pixels non-black in either, plus both images' mean over those pixels
    (a quick brightness check) and the share of the frame they cover."""
    if a.shape != b.shape:
        return {"error": f"image sizes differ: {a.shape} vs {b.shape}"}
    keep = (a.max(-1) > BLACK_MAX) | (b.max(-1) > BLACK_MAX)
    if not keep.any():
        return {"error": "both images are black"}
    x = a[keep].astype(np.float64) / 255.0
    y = b[keep].astype(np.float64) / 255.0
    mse = float(((x - y) ** 2).mean())
    return {"rmse": round(mse ** 0.5, 4),
            "psnr_db": round(-10.0 * float(np.log10(mse)), 1) if mse > 0 else None,
            "mean": round(float(x.mean()), 4), "mean_ref": round(float(y.mean()), 4),
            "coverage": round(float(keep.mean()), 3)}
