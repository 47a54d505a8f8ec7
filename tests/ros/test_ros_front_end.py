"""One home for what both ROS nodes send, log and publish: ``TeachingService.deliver`` and
``request`` drive a front end (``app.service.FrontEnd``); the nodes only fill messages. Before,
each node had its own copy and they disagreed: the ROS 2 node dropped a done teaching's reason
(which may say the robot could not back off the border) and never replaced its latched
``done b1`` after ``b1`` was undone."""

from __future__ import annotations

from pathlib import Path

from test_ros_teach_core import ready_core, teach_square

from virtual_borders.app.service import LogLevel
from virtual_borders.teaching.controller import VelocityCommand
from virtual_borders.teaching.events import Outcome, OutcomeKind


class RecordingFront:
    """A front end that writes down what it is asked to do, in order."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, str]] = []

    def send(self, command: VelocityCommand) -> None:
        self.calls.append(("send", f"{command.v:.3f} {command.omega:.3f}"))

    def log(self, level: LogLevel, message: str) -> None:
        self.calls.append((level, message))

    def publish_outcome(self, text: str) -> None:
        self.calls.append(("outcome", text))

    def publish_maps(self) -> None:
        self.calls.append(("maps", ""))

    def publish_markers(self) -> None:
        self.calls.append(("markers", ""))

    def publish_state(self) -> None:
        self.calls.append(("state", ""))

    def outcomes(self) -> list[str]:
        return [text for what, text in self.calls if what == "outcome"]


def test_a_taught_border_is_announced_with_its_reason() -> None:
    core, teacher = ready_core()
    front = RecordingFront()
    for result in teach_square(core, teacher, 0.0):
        core.deliver(result, front)
    assert front.outcomes() == ["done b1: border taught"]
    kinds = [what for what, _ in front.calls]
    at = kinds.index("outcome")
    # The log line just before the topic, the maps (with their markers) after it.
    assert "send" in kinds[:at] and front.calls[at - 1] == ("info", "teaching done b1: border taught")
    assert "maps" in kinds[at:] and "markers" not in kinds[at:]
    assert ("info", "event FINISH: red") in front.calls


def test_a_done_teaching_keeps_the_note_that_the_robot_could_not_back_off() -> None:
    core, teacher = ready_core()
    teach_square(core, teacher, 0.0)
    note = "border taught; the robot could not back off the border: it did not get clear within 20 s"
    assert core.outcome_text(Outcome(OutcomeKind.DONE, None, note, 0.0)) == f"done b1: {note}"
    assert core.outcome_text(Outcome(OutcomeKind.FAILED, None, "", 0.0)) == "failed"


def test_undo_replaces_the_latched_done_with_what_was_removed(tmp_path: Path) -> None:
    core, teacher = ready_core(tmp_path)
    teach_square(core, teacher, 0.0)
    front = RecordingFront()
    result = core.request(core.undo, "~/undo", front)
    assert result.success
    assert front.outcomes() == ["removed b1: by ~/undo, 0 borders left"]
    kinds = [what for what, _ in front.calls]
    assert kinds.index("maps") < kinds.index("outcome")
    assert front.calls[-1] == ("info", f"~/undo: {result.message}")


def test_a_refused_request_is_a_warning_and_announces_nothing() -> None:
    core, teacher = ready_core()
    teach_square(core, teacher, 0.0)
    front = RecordingFront()
    result = core.request(lambda: core.remove("b9"), "~/remove", front)
    assert not result.success
    assert front.outcomes() == [] and ("maps", "") not in front.calls
    assert front.calls[-1] == ("warn", f"~/remove: {result.message}")


def test_a_border_removed_on_the_web_page_is_announced_on_the_outcome_too() -> None:
    """The ROS 1 node's web page edits the same service; after each edit the node republishes.
    Before, only the maps went out and ``~outcome`` stayed ``done b1`` for a border that is gone."""
    core, teacher = ready_core()
    teach_square(core, teacher, 0.0)
    teach_square(core, teacher, 100.0)
    assert core.remove("b1").success  # what the page's remove button does, under the node's lock
    front = RecordingFront()
    core.edited("the web page", front)
    assert front.calls[0] == ("maps", "")
    assert front.outcomes() == ["removed b1: by the web page, 1 border left"]
    core.edited("the web page", front)  # announced once
    assert front.outcomes() == ["removed b1: by the web page, 1 border left"]


def test_a_border_removed_by_another_writer_is_announced_as_theirs(tmp_path: Path) -> None:
    """The service picks up another writer's save (the web page polls for it); the removal is
    announced with the next edit, named for that writer rather than for the page."""
    from virtual_borders.io.workspace import Workspace

    core, teacher = ready_core(tmp_path, auto_save=True)
    teach_square(core, teacher, 0.0)
    teach_square(core, teacher, 100.0)
    Workspace.open(tmp_path / "out" / "taught.yaml", None).remove("b1")  # the CLI, say
    assert core.refresh()
    front = RecordingFront()
    core.edited("the web page", front)
    assert front.outcomes() == ["removed b1: by another writer's save, 1 border left"]
