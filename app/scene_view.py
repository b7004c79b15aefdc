"""The 3D view: the world's static geoms as viser meshes, the spheres, their masses and trails.

The terrain comes from ``app.meshes`` (the compiled MuJoCo model itself), so any scene file shows
as MuJoCo sees it. Each sphere is a see-through shell on a frame whose axes are the slider rails,
with its three coloured masses inside; poses are pushed as one atomic update per frame.
"""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from dataclasses import dataclass
from typing import Any

import numpy as np
import trimesh
import trimesh.visual
import viser
from numpy.typing import NDArray

from ..core.session.readout import Poses
from ..core.world.build import World
from ..core.world.robot import AXES, MASS_RGBA, MASS_VISUAL_RADIUS, SHELL_RGBA
from ..core.world.terrain import HeightMap, relief_colour
from .meshes import GeomMesh, static_geom_meshes

GROUND_STEP = 10.0  # an infinite floor's drawn piece moves in steps of two grid sections
TRAIL_COLOURS = ((235, 95, 0), (140, 40, 200), (0, 150, 150), (200, 20, 110))
MASS_DRAW_SCALE = 1.5  # masses drawn a little larger than their collision-free visual radius
RELIEF_GRID_RGB = (45, 62, 45)  # the grid that follows a relief, one line per diameter
RELIEF_GRID_LIFT = 0.03  # drawn this far above the surface so the surface does not hide it
CAMERA_DIRECTION = np.array([-0.45, -0.6, 0.75])  # from the looked-at point, south-west, up
WALL_OPACITY = 0.35  # walls and other obstacles: see-through, so they never hide a sphere
OPEN_OVERVIEW_M = 8.0  # the overview of an open floor looks from at least this far
FRAMED_HALF_ANGLE = np.radians(30.0)  # what the overview fits in: viser's 75 degree view,
# narrowed by a canvas taller than wide between the two panels (0.84 wide: 33 degrees)
FRAMED_MARGIN = 3.0  # radii: a framed sphere is whole, and its label above it too
FOLLOW_DISTANCE = 6.0  # diameters from the followed sphere, the default in every world
TWIN_SHELL_RGB = (90, 90, 100)  # the frozen twin: a dark grey, fainter shell
TWIN_OPACITY = 0.18
TWIN_TRAIL_RGB = (110, 110, 120)
TWIN_LANE = 2.5  # diameters: on an open floor the twin's own world is drawn this far aside
LABEL_LIFT = 1.3  # radii above a sphere's centre, where its label floats


def rgb255(rgba: tuple[float, ...]) -> tuple[int, int, int]:
    """A 0..1 colour as 0..255 integers (alpha dropped)."""
    r, g, b = (round(255 * min(max(c, 0.0), 1.0)) for c in rgba[:3])
    return r, g, b


def trail_bytes(trail: NDArray[np.float64]) -> int:
    """What ``SceneView.show_trail`` sends for a trail (K, R, 3): float32 segment ends and
    their 8-bit colours."""
    segments = max(len(trail) - 1, 0) * trail.shape[1]
    return segments * 2 * (3 * 4 + 3)


@dataclass(frozen=True)
class RobotNodes:
    """The scene nodes of one sphere."""

    body: viser.FrameHandle
    masses: tuple[viser.IcosphereHandle, ...]
    trail: viser.LineSegmentsHandle
    label: viser.LabelHandle | None = None  # "learner" or "frozen twin" when a twin runs


def terrain_mesh(meshes: list[GeomMesh]) -> trimesh.Trimesh:
    """The solid geoms joined into one mesh with vertex colours; heightfields are coloured by
    height (dark green low, light sand high, the film's colours), so the relief reads even
    under flat lighting and in a close view."""
    heights = [m.mesh.vertices[:, 2] for m in meshes if m.kind == "hfield"]
    low = min((h.min() for h in heights), default=0.0)
    high = max((h.max() for h in heights), default=1.0)
    parts = []
    for geom in meshes:
        part = geom.mesh.copy()
        colour = np.tile(np.array(rgb255(geom.rgba), dtype=float), (len(part.vertices), 1))
        if geom.kind == "hfield":
            level = (part.vertices[:, 2] - low) / max(high - low, 1e-9)
            colour = 255.0 * relief_colour(level)
        rgb = np.clip(colour, 0, 255).astype(np.uint8)
        part.visual = trimesh.visual.ColorVisuals(part, vertex_colors=rgb)
        parts.append(part)
    joined = trimesh.util.concatenate(parts)
    assert isinstance(joined, trimesh.Trimesh)  # typed Geometry; Trimesh parts join to one
    return joined


def relief_grid(relief: HeightMap) -> NDArray[np.float32]:
    """Segments (K, 2, 3) of a grid over the whole relief, one line per diameter, following
    the surface (sampled every half diameter) just above it."""
    centre = np.array([relief.xs.mean(), relief.ys.mean()])
    half = float(min(np.ptp(relief.xs), np.ptp(relief.ys))) / 2
    segments = relief.grid_lines(centre, np.floor(half), step=0.5)
    segments[..., 2] += RELIEF_GRID_LIFT
    return segments.astype(np.float32)


def start_view(
    world: World, meshes: list[GeomMesh], spheres: NDArray | None = None, radius: float = 0.5
) -> tuple[NDArray, NDArray]:
    """Camera position and look-at point that show the spheres (where they are drawn, maybe
    with their recent path, when ``spheres`` (K, 3) is given; else where they start) and any
    finite terrain; an infinite floor alone adds nothing, so on the plane the overview is of
    the spheres, not of an empty stretch of grid, and near enough to see them: every sphere
    of ``radius`` whole inside FRAMED_HALF_ANGLE of the view's axis."""
    here = world.start_positions if spheres is None or not len(spheres) else spheres
    terrain = [m.mesh.bounds for m in meshes if not m.is_plane]
    box = np.concatenate([here, *terrain])
    low, high = box.min(axis=0), box.max(axis=0)
    centre = np.asarray(here, dtype=float).mean(axis=0)
    centre[:2] = (low[:2] + high[:2]) / 2
    spread = float(np.linalg.norm(high - low))
    if terrain:
        distance = float(np.clip(0.9 * spread, 5.0, 60.0))
    else:  # the box's bounding sphere, widened by a sphere and its label, fits the view
        framed = (spread / 2 + FRAMED_MARGIN * radius) / np.sin(FRAMED_HALF_ANGLE)
        distance = float(np.clip(framed, OPEN_OVERVIEW_M, 60.0))
    direction = CAMERA_DIRECTION / np.linalg.norm(CAMERA_DIRECTION)
    return centre + distance * direction, centre


FOLLOW_SENT_KEPT = 900  # camera positions sent to a client that its reports may still show:
# 30 s at 30 Hz, for a browser that fell that far behind (a slow machine loading the page)
SAME_POSITION = 1e-4  # m: a reported camera position this close to one sent is that one


class SentPositions:
    """The last FOLLOW_SENT_KEPT camera positions sent to one client, in a ring: kept as one
    array, so asking whether a report is one of them costs no conversion per frame."""

    def __init__(self) -> None:
        self.positions = np.full((FOLLOW_SENT_KEPT, 3), np.nan)
        self.count = 0

    def add(self, position: NDArray) -> None:
        self.positions[self.count % FOLLOW_SENT_KEPT] = position
        self.count += 1

    def holds(self, position: NDArray) -> bool:
        """Whether ``position`` is one of those sent (slots never filled are NaN: never)."""
        gaps = np.abs(self.positions - position).max(axis=1)
        return bool(np.any(gaps <= SAME_POSITION))


class FollowCameras:
    """The following camera of every client, kept by the server: each client's offset from
    the followed sphere is its own, and changes only when the person orbits or zooms.

    A client reports its camera at its own frame rate, and a report may be older than what
    the server last sent, or made between the new position and the new look-at point of one
    update. Taking every report's offset as the person's choice made the camera drift away
    from a sphere on the move, the faster the slower the browser drew (at 3 to 6 frames a
    second the sphere was a dot within a minute). So a report whose position is one the
    server sent keeps the server's offset; any other position is the person's, and its
    offset from its look-at point is the new one. Nothing depends on the frame rate.

    A client the server has not placed yet gets ``default`` (the offset the lab last aimed
    with): its first report is the browser's own start camera (viser's (3, 3, 3) from the
    look-at point, north-east), which is nobody's choice; taken as the person's, it put the
    overview a few metres from the spheres, the learner huge at the edge of the picture.
    Until a client's browser has shown a position the server sent, what it reports is still
    its own start camera, so those reports keep the server's offset too; taken as the
    person's, one that arrived after the server placed the camera left the follow camera at
    the start camera's distance (4.9 to 5.2 m, not 6, in Chromium and in CI). Whether the
    browser has shown one is learnt from its reports alone (``on_update``): viser keeps what
    the server sets as the camera's state until the next report, so reading the state back
    after a placement says nothing about the browser. A browser that lags by seconds reports
    old positions: they are still ones the server sent, as long as they are among the last
    kept."""

    def __init__(self) -> None:
        self.offsets: dict[int, NDArray[np.float64]] = {}
        self.sent: dict[int, SentPositions] = {}
        self.applied: set[int] = set()  # clients whose browser has shown a position sent
        self.default: NDArray[np.float64] | None = None

    def place(self, cid: int, client: Any, position: NDArray, look_at: NDArray) -> None:
        """Put ``client``'s camera at ``position`` looking at ``look_at``, and remember it."""
        self.offsets[cid] = np.asarray(position, dtype=float) - np.asarray(look_at, dtype=float)
        if cid not in self.sent:  # placed for the first time: listen to what it reports
            self.sent[cid] = SentPositions()
            client.camera.on_update(self._reported_by(cid))
        self.sent[cid].add(np.asarray(position, dtype=float))
        with client.atomic():  # position first: the client moves the look-at point with it
            client.camera.position = position
            client.camera.look_at = look_at

    def offset(self, cid: int, camera: Any) -> NDArray[np.float64]:
        """The offset the client's camera keeps from the followed sphere."""
        reported = np.asarray(camera.position, dtype=float)
        kept = self.offsets.get(cid)
        sent = self.sent.get(cid)
        if kept is None and self.default is not None:  # new: the browser's start camera
            return self.default
        if kept is not None and sent is not None:
            if sent.holds(reported):  # one the server sent (maybe half applied), or its own
                return kept  # setting read back before the browser reported
            if cid not in self.applied:  # still the browser's own start camera
                return kept
        return reported - np.asarray(camera.look_at, dtype=float)  # the person moved it

    def _reported_by(self, cid: int) -> Callable[[Any], Coroutine[Any, Any, None]]:
        """A callback for ``cid``'s camera reports, marking the client once one shows a
        position the server sent. Asynchronous, so viser runs it on its event loop the moment
        the report lands, while the camera's state is still that report."""

        async def reported(camera: Any) -> None:
            sent = self.sent.get(cid)
            if sent is not None and sent.holds(np.asarray(camera.position, dtype=float)):
                self.applied.add(cid)

        return reported

    def follow(
        self, clients: dict[int, Any], target: NDArray[np.float64], length: float | None
    ) -> None:
        """Move each client's camera to ``target`` plus its offset (scaled to ``length``
        metres when given), unless it is there already."""
        for cid in set(self.offsets) - set(clients):
            self.offsets.pop(cid, None)
            self.sent.pop(cid, None)
            self.applied.discard(cid)
        target = np.asarray(target, dtype=float)
        if length is not None and self.default is not None:  # new clients: this far too
            self.default = self.default / max(float(np.linalg.norm(self.default)), 1e-9) * length
        for cid, client in clients.items():
            camera = client.camera
            offset = self.offset(cid, camera)
            if length is not None:
                offset = offset / max(float(np.linalg.norm(offset)), 1e-9) * length
            position = target + offset
            if np.allclose(camera.look_at, target, atol=1e-3) and np.allclose(
                camera.position, position, atol=1e-3
            ):
                self.offsets[cid] = offset
                continue
            self.place(cid, client, position, target)


class SceneView:
    """Owns every 3D node of the lab; ``build`` for a new world, ``show`` for a new frame."""

    def __init__(self, server: viser.ViserServer) -> None:
        self.server = server
        self.handles: list[viser.SceneNodeHandle] = []
        self.robots: list[RobotNodes] = []
        self.ground_rgb = (200, 200, 200)
        self.radius = 0.5
        self.look_at = np.zeros(3)
        self.trails_visible = True
        self.following = FollowCameras()
        self.open = False  # set by build: whether the world is an open floor alone
        self.learners = 0  # spheres of the learner's world; those after them are the twin's
        self.twin_offset = np.zeros(3)  # where the twin's world is drawn from the learner's
        self.fill_light = server.scene.add_light_hemisphere(
            "/fill_light", sky_color=(255, 255, 255), ground_color=(120, 120, 130), intensity=1.2
        )

    def set_lighting(self, studio: bool) -> None:
        """Studio: image-based light and shadows (best with a GPU); else plain, cheap lights.

        Without a GPU the browser renders in software, where the environment map and shadow
        maps cost about ten times the rest of the scene."""
        scene = self.server.scene
        scene.configure_environment_map("warehouse" if studio else None)
        scene.configure_default_lights(True, cast_shadow=studio)
        self.fill_light.visible = not studio

    def build(self, world: World, radius: float, twins: int = 0) -> None:
        """Replace the scene with ``world``: terrain, ground grid, spheres, and ``twins``
        spheres of a frozen twin's world (app/twin.py), each labelled; aim new clients."""
        for handle in self.handles:
            handle.remove()
        self.handles, self.robots, self.radius = [], [], radius
        self.ground_nodes: list[Any] = []  # drawn pieces of an infinite floor: they follow
        self.ground_offset = np.zeros(2)
        scene = self.server.scene
        meshes = static_geom_meshes(world.model)
        opaque = [g for g in meshes if not g.is_plane and g.rgba[3] >= 0.999]
        ground = [g for g in opaque if g.kind == "hfield"]
        walls = [g for g in opaque if g.kind != "hfield"]
        if ground:  # one node for all terrain: hundreds of tiles draw as one
            self.handles.append(scene.add_mesh_trimesh("/world/terrain", terrain_mesh(ground)))
            relief = HeightMap.of(world.model)
            if relief is not None:
                self.handles.append(
                    scene.add_line_segments(
                        "/world/relief_grid", relief_grid(relief), RELIEF_GRID_RGB,
                        thickness=1.5, thickness_units="screen",
                    )
                )  # fmt: skip
        if walls:  # see-through, so a wall between the camera and a sphere hides nothing
            joined = terrain_mesh(walls)
            self.handles.append(
                scene.add_mesh_simple(
                    "/world/walls", joined.vertices, joined.faces, color=rgb255(walls[0].rgba),
                    opacity=WALL_OPACITY, side="double", cast_shadow=False,
                )
            )  # fmt: skip
        for index, geom in enumerate(g for g in meshes if g not in opaque):
            node = scene.add_mesh_simple(
                f"/world/{index}_{geom.name}",
                geom.mesh.vertices,
                geom.mesh.faces,
                color=rgb255(geom.rgba),
                opacity=None if geom.rgba[3] >= 0.999 else geom.rgba[3],
                side="double" if geom.is_plane else "front",
                cast_shadow=not geom.is_plane,
                receive_shadow=True,
            )
            self.handles.append(node)
            if geom.infinite:
                self.ground_nodes.append(node)
        self._add_grid(meshes)
        if self.ground_nodes:
            self.ground_nodes.append(self.handles[-1])  # the grid lies on that floor
        self.learners = learners = len(world.robot_names)
        for r in range(learners + twins):
            self.robots.append(self._add_robot(r, radius, twin=r >= learners, labelled=twins > 0))
        self.world, self.meshes = world, meshes
        self.open = not any(not m.is_plane for m in meshes)  # an infinite floor, no more
        # The twin runs in a world of its own. An open floor is the same everywhere, so its
        # copy is drawn beside the learner's (side by side from the start); in a bounded
        # world it is drawn where it is, a faint sphere the learner passes through.
        self.twin_offset = np.array([0.0, TWIN_LANE * 2.0 * radius if self.open else 0.0, 0.0])
        self.first_sphere = world.start_positions[0].copy()

    def aim(
        self,
        clients: dict[int, viser.ClientHandle],
        follow: bool,
        distance: float,
        spheres: NDArray | None = None,
    ) -> None:
        """Point new clients and ``clients``: at the followed sphere from ``distance`` diameters
        (south-west and above), or at the whole world with ``spheres`` (K, 3: where they
        are and have been lately) in view."""
        if follow:
            direction = CAMERA_DIRECTION / np.linalg.norm(CAMERA_DIRECTION)
            look_at = self.first_sphere
            position = look_at + distance * 2.0 * self.radius * direction
        else:
            position, look_at = start_view(self.world, self.meshes, spheres, self.radius)
        self.look_at = look_at
        self.following.default = np.asarray(position - look_at, dtype=float)
        self.server.initial_camera.position = position
        self.server.initial_camera.look_at = look_at
        for cid, client in clients.items():
            self.following.place(cid, client, position, look_at)

    def _add_grid(self, meshes: list[GeomMesh]) -> None:
        """A ground grid on the lowest plane (or under the terrain), one line per diameter."""
        planes = [m for m in meshes if m.is_plane]
        ground = planes or meshes
        if ground:
            bounds = np.stack([m.mesh.bounds for m in ground])
            low, high = bounds[:, 0].min(axis=0), bounds[:, 1].max(axis=0)
            self.ground_rgb = rgb255(ground[0].rgba)
        else:
            low, high = np.array([-20.0, -20.0, 0.0]), np.array([20.0, 20.0, 0.0])
        size = np.minimum(high[:2] - low[:2], 200.0)
        centre = (low[:2] + high[:2]) / 2
        self.handles.append(
            self.server.scene.add_grid(
                "/world/grid",
                width=float(size[0]),
                height=float(size[1]),
                cell_size=1.0,
                section_size=5.0,
                cell_color=(150, 155, 160),
                section_color=(110, 115, 120),
                fade_distance=60.0,
                position=(float(centre[0]), float(centre[1]), float(low[2]) + 0.003),
            )
        )

    def _add_robot(self, r: int, radius: float, twin: bool, labelled: bool) -> RobotNodes:
        """Sphere ``r``'s nodes; a twin's shell and trail are grey and fainter."""
        scene = self.server.scene
        body = scene.add_frame(
            f"/robot{r}", axes_length=1.08 * radius, axes_radius=0.012, origin_radius=0.02
        )
        shell = scene.add_icosphere(
            f"/robot{r}/shell",
            radius=radius,
            color=TWIN_SHELL_RGB if twin else rgb255(SHELL_RGBA),
            opacity=TWIN_OPACITY if twin else 0.3,
            subdivisions=4,
            side="double",
        )
        masses = tuple(
            scene.add_icosphere(
                f"/mass{r}_{axis}",
                radius=MASS_DRAW_SCALE * MASS_VISUAL_RADIUS,
                color=rgb255(MASS_RGBA[i]),
                subdivisions=2,
            )
            for i, axis in enumerate(AXES)
        )
        trail = scene.add_line_segments(
            f"/trail{r}",
            np.zeros((1, 2, 3)),
            self._trail_rgb(r),
            thickness=4.0,
            thickness_units="screen",
            visible=self.trails_visible,
        )
        self.handles += [shell, body, *masses, trail]  # the child before its parent
        label = None
        if labelled:  # a label of its own, not the body's child: it must not turn with it
            text = "frozen twin" if twin else ("learner" if self.learners == 1 else f"robot {r}")
            label = scene.add_label(f"/label{r}", text, anchor="bottom-center")
            self.handles.append(label)
        return RobotNodes(body, masses, trail, label)

    def _trail_rgb(self, r: int) -> tuple[int, int, int]:
        if r >= self.learners:
            return TWIN_TRAIL_RGB
        return TRAIL_COLOURS[r % len(TRAIL_COLOURS)]

    def _drawn_at(self, r: int) -> NDArray[np.float64]:
        """How far sphere ``r`` is drawn from where it is: the twin's world may lie aside."""
        return self.twin_offset if r >= self.learners else np.zeros(3)

    def drawn(self, centres: NDArray[np.float64]) -> NDArray[np.float64]:
        """Where spheres at ``centres`` (..., R, 3) are drawn: the twin's aside on a plane.
        The cameras frame these, not the positions in the twin's own world."""
        centres = np.asarray(centres, dtype=float)
        aside = np.array([self._drawn_at(r) for r in range(centres.shape[-2])])
        return centres + aside.reshape((1,) * (centres.ndim - 2) + aside.shape)

    def overview(self, clients: dict[int, viser.ClientHandle], centres: NDArray) -> None:
        """On an open floor: keep every sphere (drawn at ``centres``, R x 3) in each client's
        view, from the side the person orbited to and as near as framing them allows."""
        position, look_at = start_view(self.world, self.meshes, centres, self.radius)
        self.following.follow(clients, look_at, float(np.linalg.norm(position - look_at)))

    def show(self, poses: Poses) -> None:
        """Move every sphere and mass to ``poses``, as one atomic update."""
        with self.server.atomic():
            for r, nodes in enumerate(self.robots[: len(poses.centre)]):
                aside = self._drawn_at(r)
                nodes.body.position = poses.centre[r] + aside
                nodes.body.wxyz = poses.wxyz[r]
                for axis, mass in enumerate(nodes.masses):
                    mass.position = poses.masses[r, axis] + aside
                if nodes.label is not None:
                    lift = np.array([0.0, 0.0, LABEL_LIFT * self.radius])
                    nodes.label.position = poses.centre[r] + aside + lift

    def show_trail(self, trail: NDArray[np.float64]) -> None:
        """Draw each sphere's recent path (K, R, 3) on the ground, fading into it with age."""
        if len(trail) < 2:
            return
        ground = np.array(self.ground_rgb, dtype=float)
        # Colour strength from 0.15 for the oldest segment up to 1 for the newest.
        age = 0.15 + 0.85 * np.linspace(0.0, 1.0, len(trail) - 1)[:, None, None] ** 0.7
        with self.server.atomic():
            for r, nodes in enumerate(self.robots[: trail.shape[1]]):
                path = trail[:, r] + self._drawn_at(r)
                path[:, 2] -= self.radius - 0.01
                segments = np.stack([path[:-1], path[1:]], axis=1)
                colour = np.array(self._trail_rgb(r), dtype=float)
                colours = ground + (colour - ground) * np.broadcast_to(age, segments.shape)
                nodes.trail.points = segments.astype(np.float32)  # viser stores float32
                nodes.trail.colors = colours.astype(np.uint8)

    def show_trails(self, visible: bool) -> None:
        """Show or hide every trail."""
        self.trails_visible = visible
        for nodes in self.robots:
            nodes.trail.visible = visible

    def keep_ground_under(self, xy: NDArray[np.float64]) -> None:
        """Move an infinite floor's drawn piece (and its grid) under ``xy`` in whole grid
        sections, so the sphere never rolls off the edge of what is drawn and the lines stay
        where they are in the world."""
        if not self.ground_nodes:
            return
        offset = np.round(np.asarray(xy[:2]) / GROUND_STEP) * GROUND_STEP
        if np.array_equal(offset, self.ground_offset):
            return
        shift = offset - self.ground_offset
        self.ground_offset = offset
        with self.server.atomic():
            for node in self.ground_nodes:
                x, y, z = node.position
                node.position = (float(x + shift[0]), float(y + shift[1]), float(z))

    def follow(
        self,
        clients: dict[int, viser.ClientHandle],
        target: NDArray[np.float64],
        distance: float | None = None,
    ) -> None:
        """Keep each client's camera at its own offset from ``target`` (see FollowCameras);
        with ``distance`` (diameters, when the slider moved) also set how far it is."""
        length = None if distance is None else distance * 2.0 * self.radius
        self.following.follow(clients, target, length)
