"""How a geom looks, read from the compiled model, for every renderer of ours (the lab's
meshes, the film)."""

from __future__ import annotations

import mujoco
import numpy as np


def plain_colour(model: mujoco.MjModel, geom: int) -> np.ndarray:
    """The RGBA a geom shows, its material's texture averaged into one colour."""
    material = int(model.geom_matid[geom])
    if material < 0:
        return model.geom_rgba[geom].copy()
    rgba = model.mat_rgba[material].copy()
    texture = int(model.mat_texid[material, int(mujoco.mjtTextureRole.mjTEXROLE_RGB)])
    if texture >= 0:
        channels = int(model.tex_nchannel[texture])
        count = int(model.tex_width[texture] * model.tex_height[texture] * channels)
        adr = int(model.tex_adr[texture])
        pixels = model.tex_data[adr : adr + count].reshape(-1, channels)
        rgba[:3] *= pixels[:, :3].mean(axis=0) / 255.0
    return rgba
