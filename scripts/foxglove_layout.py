"""Write the Foxglove layout that ships beside the recordings (bags/foxglove_layout.json).

    python scripts/foxglove_layout.py [OUT]

Built with Foxglove's own SDK (foxglove.layouts), so the file is the JSON Foxglove's "Import layout from
file" reads. Panels: the 3D robot (URDF from /robot_description, the TF tree from /tf and /tf_static, in
the odom frame, following the base: placed by the onboard estimate where the estimator ran, a real robot's
recording included, else by the simulator's ground truth, whose world is odom at the start), measured vs
commanded position of the front-left leg and the waist (/joint_states vs /joint_commands), the
centre-of-mass height (the estimate's /estimate/com beside the simulator's /sim/com) and the policy state
(/policy/state). Joint indices come from the joint order of the topic contract.
"""

from __future__ import annotations

import sys
from pathlib import Path

import foxglove.layouts as fl

from efgcl_interface import topics
from kleiyn_description import robot

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "bags" / "foxglove_layout.json"
PLOTTED = ("FL_scapula_joint", "FL_thigh_joint", "FL_calf_joint", "waist_joint")
COLOURS = ("#4e98e2", "#f5774d", "#61cbff", "#a395e2")


def joint_plot(joint: str, colour: str) -> fl.PlotPanel:
    i = robot.JOINT_NAMES.index(joint)
    return fl.PlotPanel(
        title=f"{joint}: q vs q*",
        config=fl.PlotConfig(
            paths=[
                fl.PlotSeries(
                    value=f"/joint_states.position[{i}]",
                    label="q (joint_states)",
                    color=colour,
                    timestamp_method="headerStamp",
                ),
                fl.PlotSeries(
                    value=f"/joint_commands.position[{i}]",
                    label="q* (joint_commands)",
                    color=colour,
                    line_style="dashed",
                    timestamp_method="headerStamp",
                ),
            ],
            show_legend=True,
            y_axis_label="rad",
        ),
    )


def layout() -> fl.Layout:
    three_d = fl.ThreeDeePanel(
        title="KLEIYN",
        config=fl.ThreeDeeConfig(
            fixed_frame=topics.ODOM_FRAME,
            follow_tf=robot.BASE_LINK,
            follow_mode="follow-position",
            topics={"/robot_description": fl.BaseRendererUrdfTopicSettings(visible=True)},
        ),
    )
    com = fl.PlotPanel(
        title="centre of mass height",
        config=fl.PlotConfig(
            paths=[
                fl.PlotSeries(
                    value=f"/{topics.ESTIMATE_COM}.point.z",
                    label="CoM z (onboard estimate)",
                    timestamp_method="headerStamp",
                ),
                fl.PlotSeries(
                    value="/sim/com.point.z",
                    label="CoM z (sim ground truth)",
                    line_style="dashed",
                    timestamp_method="headerStamp",
                ),
            ],
            y_axis_label="m",
        ),
    )
    state = fl.StateTransitionsPanel(
        title="policy state",
        config=fl.StateTransitionsConfig(paths=[fl.StateTransitionsSeries(value="/policy/state.data", label="state")]),
    )
    plots = [fl.SplitItem(content=joint_plot(j, c)) for j, c in zip(PLOTTED, COLOURS)]
    right = fl.SplitContainer(
        direction="column", items=plots + [fl.SplitItem(content=com), fl.SplitItem(content=state, proportion=0.5)]
    )
    return fl.Layout(
        content=fl.SplitContainer(
            direction="row", items=[fl.SplitItem(content=three_d, proportion=1.4), fl.SplitItem(content=right)]
        )
    )


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else OUT
    out.write_text(layout().to_json() + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
