"""The paper's worlds as data: height maps and wall rings, written out as MJCF scene files.

``python -m letitroll.core.world.terrain`` regenerates ``scenes/basin.xml``, ``hills.xml`` and
``corridor.xml`` with their sidecars (start poses and the geometry the metrics need). The
files are committed, so a scene loads in MuJoCo's own viewer without this module.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from .scene import SCENES_DIR, SceneInfo

Array = NDArray[np.float64]

# Walls carry no contact parameters of their own: the shell's (robot config, higher geom
# priority) hold on walls as on the floor, one coefficient everywhere as in LpzRobots.
FLOOR_MATERIAL = """  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.84 0.86" rgb2="0.72 0.75 0.78"
             width="512" height="512"/>
    <material name="floor" texture="grid" texrepeat="{repeat} {repeat}" reflectance="0.05"/>
    <material name="terrain" rgba="0.62 0.72 0.58 1"/>
    <material name="wall" rgba="0.75 0.62 0.5 1"/>
{extra_assets}  </asset>"""

GENERATOR = "`python -m letitroll.core.world.terrain`"  # named in each file it writes

# Colours of the relief, from the lowest point of a terrain (level 0) to the highest (1):
# dark green in the hollows, light sand on the tops, so height reads in any view.
RELIEF_RAMP = np.array([[0.22, 0.40, 0.30], [0.50, 0.66, 0.42], [0.93, 0.87, 0.64]])


def relief_colour(level: Array) -> Array:
    """RGB (0..1) of the relief at ``level`` (0 lowest .. 1 highest), shape (..., 3).

    The ramp runs on the square root of the level, so the hollows, where a sphere spends
    its time, get as much of it as the tops: the bottom of the bowl is not one green."""
    t = np.sqrt(np.clip(np.asarray(level, dtype=float), 0.0, 1.0)) * (len(RELIEF_RAMP) - 1)
    index = np.minimum(t.astype(int), len(RELIEF_RAMP) - 2)
    fraction = (t - index)[..., None]
    return RELIEF_RAMP[index] * (1 - fraction) + RELIEF_RAMP[index + 1] * fraction


class HeightMap:
    """The top surface of a model's static heightfields on one lattice, for drawing lines
    that follow the ground (None from ``of`` when the model has no such relief)."""

    def __init__(self, xs: Array, ys: Array, heights: Array) -> None:
        self.xs, self.ys, self.heights = xs, ys, heights  # heights[row along y, column along x]
        self.low, self.high = float(heights.min()), float(heights.max())

    @classmethod
    def of(cls, model: mujoco.MjModel) -> HeightMap | None:
        """Every axis-aligned heightfield of the world body joined, or None if there is none
        or they do not share one lattice."""
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        points = []
        for geom in range(model.ngeom):
            if model.geom_type[geom] != mujoco.mjtGeom.mjGEOM_HFIELD or model.geom_bodyid[geom]:
                continue
            if not np.allclose(data.geom_xmat[geom], np.eye(3).ravel()):
                return None
            field = int(model.geom_dataid[geom])
            nrow, ncol = int(model.hfield_nrow[field]), int(model.hfield_ncol[field])
            sx, sy, top, _ = model.hfield_size[field]
            adr = int(model.hfield_adr[field])
            z = model.hfield_data[adr : adr + nrow * ncol].reshape(nrow, ncol) * top
            x, y = np.meshgrid(np.linspace(-sx, sx, ncol), np.linspace(-sy, sy, nrow))
            centre = data.geom_xpos[geom]
            points.append(np.column_stack([(x + centre[0]).ravel(), (y + centre[1]).ravel(),
                                           (z + centre[2]).ravel()]))  # fmt: skip
        if not points:
            return None
        every = np.concatenate(points)
        xs, column = np.unique(np.round(every[:, 0], 6), return_inverse=True)
        ys, row = np.unique(np.round(every[:, 1], 6), return_inverse=True)
        xs, ys = xs.astype(np.float64), ys.astype(np.float64)
        heights = np.full((len(ys), len(xs)), np.nan)
        heights[row, column] = every[:, 2]
        if np.isnan(heights).any():
            return None
        return cls(xs, ys, heights)

    def at(self, x: Array, y: Array) -> Array:
        """Heights at points (x, y) by bilinear interpolation (clamped at the edges)."""
        x = np.clip(np.asarray(x, dtype=float), self.xs[0], self.xs[-1])
        y = np.clip(np.asarray(y, dtype=float), self.ys[0], self.ys[-1])
        j = np.clip(np.searchsorted(self.xs, x) - 1, 0, len(self.xs) - 2)
        i = np.clip(np.searchsorted(self.ys, y) - 1, 0, len(self.ys) - 2)
        u = (x - self.xs[j]) / (self.xs[j + 1] - self.xs[j])
        v = (y - self.ys[i]) / (self.ys[i + 1] - self.ys[i])
        h = self.heights
        return (h[i, j] * (1 - u) * (1 - v) + h[i, j + 1] * u * (1 - v)
                + h[i + 1, j] * (1 - u) * v + h[i + 1, j + 1] * u * v)  # fmt: skip

    def level(self, z: Array) -> Array:
        """Heights as 0 (lowest) .. 1 (highest) of this terrain."""
        return (np.asarray(z) - self.low) / max(self.high - self.low, 1e-9)

    def grid_lines(
        self, centre: Array, half: float, spacing: float = 1.0, step: float = 1.0
    ) -> Array:
        """Segments (K, 2, 3) of a grid every ``spacing`` within ``half`` of ``centre`` (x, y)
        that follows the surface, sampled every ``step`` along each line."""
        base = np.round(np.asarray(centre[:2]) / spacing) * spacing
        offsets = np.arange(-half, half + 1e-9, spacing)
        along = np.arange(-half, half + 1e-9, step)
        segments = []
        for axis in (0, 1):
            lines = base[axis] + offsets  # x of lines along y (axis 0), then y of lines along x
            run = base[1 - axis] + along
            a, b = np.meshgrid(lines, run, indexing="ij")  # (lines, samples)
            x, y = (a, b) if axis == 0 else (b, a)
            points = np.stack([x, y, self.at(x, y)], axis=-1)
            segments.append(np.stack([points[:, :-1], points[:, 1:]], axis=2).reshape(-1, 2, 3))
        return np.concatenate(segments)


def bowl_heights(half_size: float, samples: int, radius: float, depth: float) -> Array:
    """A rotationally symmetric bowl: depth * (r / radius)^2, flat beyond 1.2 radius."""
    axis = np.linspace(-half_size, half_size, samples)
    x, y = np.meshgrid(axis, axis)
    r = np.minimum(np.hypot(x, y), 1.2 * radius)
    return depth * (r / radius) ** 2


def wells_heights(half_size: float, samples: int, period: float, amplitude: float) -> Array:
    """An egg-box landscape: a well every ``period`` in x and y, hills and saddles between."""
    axis = np.linspace(-half_size, half_size, samples)
    x, y = np.meshgrid(axis, axis)
    heights = amplitude * (np.cos(2 * np.pi * x / period) + np.cos(2 * np.pi * y / period))
    return heights - heights.min()


def well_centres(half_size: float, period: float) -> list[tuple[float, float]]:
    """Centres of the wells of ``wells_heights`` (where both cosines are -1)."""
    count = round(2 * half_size / period)
    offsets = [(-half_size + period / 2 + k * period) for k in range(count)]
    return [(x, y) for x in offsets for y in offsets]


def boundary_walls(half_size: float, height: float, thickness: float = 0.5) -> str:
    """Four boxes around a square field so a sphere cannot roll off its edge."""
    lines = []
    outer = half_size + thickness / 2
    for name, (x, y, sx, sy) in {
        "wall_east": (outer, 0.0, thickness / 2, outer + thickness / 2),
        "wall_west": (-outer, 0.0, thickness / 2, outer + thickness / 2),
        "wall_north": (0.0, outer, outer + thickness / 2, thickness / 2),
        "wall_south": (0.0, -outer, outer + thickness / 2, thickness / 2),
    }.items():
        lines.append(
            f'    <geom name="{name}" type="box" pos="{x:g} {y:g} {height / 2:g}" '
            f'size="{sx:g} {sy:g} {height / 2:g}" rgba="0.75 0.62 0.5 0.25"/>'
        )
    return "\n".join(lines)


def heightfield_tiles(heights: Array, half_size: float, tiles: int) -> tuple[str, str]:
    """Assets and geoms of ``heights`` cut into tiles x tiles heightfields sharing their edges.

    One big field makes every IR ray test most of its cells; small tiles let a ray of
    limited range skip all but the few tiles near the sphere.
    """
    samples = heights.shape[0]
    cells = (samples - 1) // tiles
    if cells * tiles != samples - 1:
        raise ValueError("samples - 1 must be a multiple of tiles")
    tile_half = half_size / tiles
    assets, geoms = [], []
    for i in range(tiles):  # rows: along +y
        for j in range(tiles):
            block = heights[i * cells : (i + 1) * cells + 1, j * cells : (j + 1) * cells + 1]
            low = float(block.min())
            span = max(float(block.max()) - low, 1e-4)
            # MJCF lists elevation rows top (max y) first; MuJoCo stores them bottom first.
            elevation = " ".join(f"{value:.4f}" for value in (block - low)[::-1].ravel())
            name = f"ground_{i}_{j}"
            assets.append(
                f'    <hfield name="{name}" nrow="{block.shape[0]}" ncol="{block.shape[1]}" '
                f'size="{tile_half:g} {tile_half:g} {span:.4f} 0.2"\n'
                f'            elevation="{elevation}"/>'
            )
            x = -half_size + (2 * j + 1) * tile_half
            y = -half_size + (2 * i + 1) * tile_half
            geoms.append(
                f'    <geom name="{name}" type="hfield" hfield="{name}" '
                f'pos="{x:g} {y:g} {low:.4f}" material="terrain"/>'
            )
    return "\n".join(assets) + "\n", "\n".join(geoms)


def heightfield_scene(
    name: str, comment: str, heights: Array, half_size: float, wall_height: float, tiles: int
) -> str:
    """MJCF text of a scene whose ground is the height map ``heights`` (rows along +y)."""
    assets, geoms = heightfield_tiles(heights, half_size, tiles)
    return f"""<!-- {comment} Generated by {GENERATOR}; terrain only. -->
<mujoco model="{name}">
{FLOOR_MATERIAL.format(repeat=int(half_size * 2), extra_assets=assets)}
  <worldbody>
    <light name="sun" pos="0 0 40" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="{half_size * 3:g} {half_size * 3:g} 0.1" material="floor"
          pos="0 0 -0.01"/>
{geoms}
{boundary_walls(half_size, wall_height + float(heights.max()))}
  </worldbody>
</mujoco>
"""


def ring_wall(name: str, radius: float, thickness: float, height: float, segments: int) -> str:
    """A circular wall of ``segments`` boxes whose centres lie on a circle of ``radius``."""
    centre_radius = radius
    half_length = centre_radius * math.tan(math.pi / segments) + 0.01
    lines = []
    for index in range(segments):
        angle = 2 * math.pi * index / segments
        x, y = centre_radius * math.cos(angle), centre_radius * math.sin(angle)
        degrees = math.degrees(angle)
        lines.append(
            f'    <geom name="{name}_{index}" type="box" pos="{x:.4f} {y:.4f} {height / 2:g}" '
            f'euler="0 0 {degrees:.3f}" size="{thickness / 2:g} {half_length:.4f} {height / 2:g}" '
            f'material="wall"/>'
        )
    return "\n".join(lines)


def corridor_scene(centre_radius: float, width: float, wall_height: float) -> str:
    """MJCF text of the circular corridor: two ring walls on a floor."""
    thickness = 0.4
    segments = 96
    inner = ring_wall(
        "inner", centre_radius - width / 2 - thickness / 2, thickness, wall_height, segments
    )
    outer = ring_wall(
        "outer", centre_radius + width / 2 + thickness / 2, thickness, wall_height, segments
    )
    diameter = 2 * centre_radius
    return f"""<!-- The paper's circular corridor: centre line diameter {diameter:g}, clear width
     {width:g} sphere diameters. Generated by {GENERATOR}; terrain only. -->
<mujoco model="corridor">
{FLOOR_MATERIAL.format(repeat=40, extra_assets="")}
  <worldbody>
    <light name="sun" pos="0 0 40" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="40 40 0.1" material="floor"/>
{inner}
{outer}
  </worldbody>
</mujoco>
"""


def write_heightfield(
    folder: Path, name: str, comment: str, heights: Array, half_size: float, tiles: int
) -> None:
    """Write the scene ``name`` (its .xml): ground ``heights``, edge walls 1 above its top."""
    scene = heightfield_scene(name, comment, heights, half_size, 1.0, tiles=tiles)
    (folder / f"{name}.xml").write_text(scene)


def recommended(sensors: str, rule: str, **rates: float) -> dict[str, dict[str, str | float]]:
    """A scene's recommended settings (its sidecar's): sensors and the rule at ``rates``."""
    return {"sensors": {"kind": sensors}, "controller": {"rule": rule, **rates}}


def write_scenes(folder: Path = SCENES_DIR) -> None:
    """(Re)write the generated scene files and their sidecars (the plane's file is by hand;
    its sidecar, the settings of its experiment, is written here with the others)."""
    SceneInfo(
        description="A flat floor without walls: free space.",
        recommended=recommended("axis", "homeokinetic"),
        recommended_why="the paper's Fig. 2: free space with axis sensors and the paper's rule "
        "at its own rates",
    ).write(folder / "plane.json")
    basin_half, basin_radius, basin_depth = 12.0, 10.0, 2.0
    basin = bowl_heights(basin_half, 121, basin_radius, basin_depth)
    bowl = f"A rotationally symmetric bowl, {2 * basin_radius:g} across and {basin_depth:g} deep."
    write_heightfield(folder, "basin", bowl, basin, basin_half, tiles=12)
    SceneInfo(
        description="Bowl 20 across, 2 deep; the sphere starts at the bottom.",
        layout="basin",
        starts=[(0.0, 0.0)],
        centre=(0.0, 0.0),
        recommended=recommended("axis", "homeokinetic", eps_c=0.1),
        recommended_why="the paper's Fig. 3: with eps_C 0.1 the sphere circles in the bowl "
        "more often than at the default 0.03",
    ).write(folder / "basin.json")

    hills_half, period, amplitude = 20.0, 10.0, 0.2
    hills = wells_heights(hills_half, 161, period, amplitude)
    landscape = f"A landscape of {round(2 * hills_half / period) ** 2} wells, one every {period:g}."
    write_heightfield(folder, "hills", landscape, hills, hills_half, tiles=16)
    SceneInfo(
        description="Egg-box landscape of 16 wells, 0.8 deep from hill tops, 0.4 from saddles.",
        layout="hills",
        starts=[(period / 2, period / 2)],
        wells=well_centres(hills_half, period),
        well_radius=period / 4,
        recommended=recommended("axis", "homeokinetic", eps_c=0.1, eps_a=0.02),
        recommended_why="the abstract: with eps_C 0.1 and eps_A 0.02, 8 of 10 seeds leave "
        "their first well, 2 of 5 at the defaults",
    ).write(folder / "hills.json")

    (folder / "corridor.xml").write_text(corridor_scene(10.0, 2.0, 1.5))
    SceneInfo(
        description="Circular corridor, centre line diameter 20, clear width 2.",
        layout="corridor",
        starts=[(10.0, 0.0)],
        spread="ring",
        centre=(0.0, 0.0),
        corridor_radius=10.0,
        corridor_width=2.0,
        recommended=recommended("ir", "invertmotornstep"),
        recommended_why="the paper's Fig. 5: IR sensors with the authors' InvertMotorNStep "
        "go round about 11 laps in a row, with the paper's rule about 6",
    ).write(folder / "corridor.json")


if __name__ == "__main__":
    write_scenes()
