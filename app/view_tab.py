"""The View tab: camera mode and follow distance, Record and Save replay, trails, lighting,
and the sphere the plots and the camera follow."""

from __future__ import annotations

import math

import viser

from .controls_common import PanelParts
from .gui_values import within
from .scene_view import FOLLOW_DISTANCE

CAMERA_MODES = ("follow", "overview")
FOLLOW_RANGE = (2.0, 60.0)  # diameters


class ViewTab:
    """The tab's controls; ``view`` holds the camera settings as last checked good."""

    def __init__(self, parts: PanelParts, studio_lighting: bool) -> None:
        gui, guarded, robots = parts.gui, parts.guarded, parts.config.robots
        self.camera = gui.add_dropdown(
            "Camera", CAMERA_MODES, initial_value="follow",
            hint="follow: stay with the shown robot (orbit and zoom freely); overview: "
            "the whole world",
        )  # fmt: skip
        self.follow_distance = gui.add_slider(
            "Follow distance", *FOLLOW_RANGE, 0.5, FOLLOW_DISTANCE,
            hint="How far the following camera stays from the shown robot, in diameters",
        )  # fmt: skip
        self.view: dict[str, str | float] = {"camera": "follow", "follow_distance": FOLLOW_DISTANCE}
        self.camera.on_update(guarded("camera", self._take_camera))
        self.follow_distance.on_update(guarded("follow distance", self._take_distance))
        self.record = gui.add_button(
            "Record", icon=viser.Icon.PLAYER_RECORD,
            hint="Record what the 3D view shows from now until stopped; then download "
            "it as an MP4 (rendered on the server)",
        )  # fmt: skip
        self.save_replay = gui.add_button(
            "Save replay", icon=viser.Icon.DEVICE_FLOPPY, visible=False,
            hint="The last recording as one HTML file that plays the 3D scene back in any "
            "browser, without this server (play, pause, a time slider)",
        )  # fmt: skip
        self.show_trails = gui.add_checkbox("Trails", True)
        self.studio_lighting = gui.add_checkbox(
            "Studio lighting", studio_lighting,
            hint="Environment light and shadows: nice with a GPU, slow without one",
        )  # fmt: skip
        self.robot_shown = gui.add_slider(
            "Robot shown", 0, max(robots - 1, 1), 1, 0,
            hint="The robot the plots, matrices and camera follow", visible=robots > 1,
        )  # fmt: skip
        parts.inputs |= {"camera": self.camera, "follow_distance": self.follow_distance}

    def _take_camera(self, event: viser.GuiEvent) -> None:
        """A camera mode a person chose; anything else is put back and refused."""
        if event.target.value not in CAMERA_MODES:
            self.camera.value = "overview" if self.view["camera"] == "overview" else "follow"
            raise ValueError(f"no camera mode {event.target.value!r}")
        self.view["camera"] = event.target.value

    def _take_distance(self, event: viser.GuiEvent) -> None:
        """A follow distance a person set; anything outside the slider is put back, refused."""
        try:
            self.view["follow_distance"] = within(event.target.value, *FOLLOW_RANGE)
        except ValueError:
            self.follow_distance.value = float(self.view["follow_distance"])
            raise

    def shown_robot(self, robots: int) -> int:
        """The sphere the View tab shows; a value that is no sphere counts as sphere 0."""
        value = self.robot_shown.value
        if not isinstance(value, int | float) or not math.isfinite(value):
            return 0
        return min(max(int(value), 0), robots - 1)

    def show_robots(self, robots: int, robot: int, quiet: float) -> None:
        """Fit 'Robot shown' to ``robots`` robots; put back a value that names none (unless
        a person touched it after ``quiet``)."""
        self.robot_shown.visible = robots > 1
        if self.robot_shown.max != max(robots - 1, 1):
            self.robot_shown.max = max(robots - 1, 1)
        if self.robot_shown.value != robot and self.robot_shown.update_timestamp < quiet:
            self.robot_shown.value = robot
