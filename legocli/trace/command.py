"""``legocli replay``: look at a recorded run again without simulating it (or re-simulate to verify it).

Only click and legocli's errors are imported at module level; the trace reader, OpenCV, PyBullet and
the mission are imported inside the command, so ``legocli --help`` stays fast.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from legocli.cli_support import fail
from legocli.errors import LegoError

EXIT_MISMATCH = 1
"""Exit code of ``--verify`` when the re-run differs from the trace."""


class _Size(click.ParamType):
    """``WIDTHxHEIGHT`` in pixels, e.g. ``1200x900``."""

    name = "WxH"

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        try:
            w, h = (int(v) for v in str(value).lower().split("x"))
        except ValueError:
            self.fail(f"expected WIDTHxHEIGHT in pixels, e.g. 640x480, got {value!r}", param, ctx)
        if w < 16 or h < 16 or w % 2 or h % 2:
            self.fail(f"expected even sizes of at least 16 px, got {value!r}", param, ctx)
        return (w, h)


@click.command()
@click.argument("trace_path", metavar="TRACE", type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "--plot", "plot_path", type=click.Path(path_type=Path, dir_okay=False), help="Write a top-down map (PNG)."
)
@click.option("--plot-size", type=_Size(), default="1200x900", show_default=True, help="Size of the --plot image.")
@click.option(
    "--video",
    "video_path",
    type=click.Path(path_type=Path, dir_okay=False),
    help="Render the run from its recorded poses (kinematic playback in PyBullet, no physics) to an MP4, "
    "with the simulated time and the current event overlaid: H.264 with the video extra (pip install "
    "'legocli[video]'), else MPEG-4 Part 2.",
)
@click.option("--video-size", type=_Size(), default="480x360", show_default=True, help="Frame size of --video.")
@click.option(
    "--camera",
    type=click.Choice(["follow", "upper", "lower"]),
    default="follow",
    show_default=True,
    help="View of --video: a camera following the robot, or what the robot's upper or lower camera sees.",
)
@click.option("--fps", type=click.FloatRange(1.0, 120.0), default=15.0, show_default=True, help="Video frame rate.")
@click.option(
    "--speed",
    type=click.FloatRange(0.01, 1000.0, min_open=False),
    default=4.0,
    show_default=True,
    help="Simulated seconds per second of video.",
)
@click.option(
    "--verify",
    is_flag=True,
    help="Re-simulate from the recorded config, seed, map and world and report whether every event and the "
    "final summary match the trace (exit code 1 when they do not).",
)
@click.option("--quiet", "-q", is_flag=True, help="Do not print the timeline and KPI tables.")
def replay_command(
    trace_path: Path,
    plot_path: Path | None,
    plot_size: tuple[int, int],
    video_path: Path | None,
    video_size: tuple[int, int],
    camera: str,
    fps: float,
    speed: float,
    verify: bool,
    quiet: bool,
) -> None:
    """Print the timeline of events and the KPI table of a recorded run (trace.mcap), from the trace alone.

    A file that is not MCAP, is truncated, or lacks legocli's topics is refused with one line and exit
    code 2. Open the same file in Foxglove to see the 3D scene, camera images and plots.
    """
    from rich.console import Console

    from legocli.trace.reader import read_trace
    from legocli.trace.replay import header, kpi_table, timeline_table

    try:
        trace = read_trace(trace_path)
    except LegoError as err:
        fail(err)
    out = Console(quiet=quiet)
    out.print(header(trace))
    out.print(timeline_table(trace))
    out.print(kpi_table(trace))
    status = Console(stderr=True)
    try:
        if plot_path is not None:
            from legocli.trace.plot import save_plot

            save_plot(trace, plot_path, *plot_size)
            status.print(f"wrote {plot_path}")
        if video_path is not None:
            video = _video(trace, video_path, video_size, camera, fps, speed, status)
            status.print(f"wrote {video_path} ({video.frames} frames at {fps:g} fps, {speed:g}x, {video.codec})")
            if video.note:
                status.print(f"note: {video.note}", markup=False, highlight=False)
        if verify:
            _verify(trace, Console(), status)
    except LegoError as err:
        fail(err)
    except OSError as err:
        fail(LegoError(str(err)))


def _video(trace, path: Path, size: tuple[int, int], camera: str, fps: float, speed: float, status):
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from legocli.sim.playback import KinematicPlayer
    from legocli.trace.verify import rerun_config
    from legocli.trace.video import write_video

    with (
        KinematicPlayer(rerun_config(trace), trace.world(), trace.map_spec(), *size, view=camera) as player,
        Progress(
            TextColumn("rendering"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeRemainingColumn(),
            console=status,
            transient=True,
        ) as progress,
    ):
        task = progress.add_task("video", total=None)
        return write_video(
            trace,
            path,
            player.show,
            fps,
            speed,
            lambda done, total: progress.update(task, completed=done, total=total),
            size=size,
        )


def _verify(trace, out, status) -> None:
    import tempfile

    from legocli.mission.runner import RunInputs, run_episode
    from legocli.trace.verify import compare, rerun_config

    cfg = rerun_config(trace)
    inputs = RunInputs(trace.map_spec(), trace.metadata["map_path"], trace.world(), trace.seed)
    with tempfile.TemporaryDirectory(prefix="legocli-verify-") as tmp, status.status("re-simulating…"):
        summary = run_episode(cfg, inputs, Path(tmp), trace.metadata["command"], trace.overrides, trace.cell)
    report = compare(trace, summary)
    if report.matched:
        what = "every event" + (" and the final summary" if report.summary_compared else "")
        out.print(f"[green]verify: match[/] — {what} of the re-run equal the trace ({report.events_recorded} events)")
        if not report.summary_compared:
            out.print("[yellow]the trace has no /kpi (the run stopped early): the final state was not compared[/]")
        return
    out.print("[red]verify: MISMATCH[/] — the re-run differs from the trace:", highlight=False)
    for line in report.differences:
        out.print(f"  {line}", highlight=False, markup=False)
    sys.exit(EXIT_MISMATCH)
