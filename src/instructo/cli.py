"""The ``instructo`` command: ``demo`` (the paper's experiment), ``evaluate`` (a skill over many
randomized scenes), ``serve`` (the remote service), ``graph`` (Cypher from the shell), ``tree``
(a skill's tree as BehaviorTree.CPP XML or Graphviz), ``ros2-twin`` (the twin as a ROS 2 node),
``calibrate-camera`` (the camera's pose from a board), ``perception-node`` (the contract's ``locate``
from a camera's ROS 2 topics) and ``camera-publisher`` (the twin's camera on RealSense topic names).

Only instructo's own errors are caught, and printed plainly with exit code 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from typing import Any

from instructo.errors import InstructoError
from instructo.geometry import Pose


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "run"):
        parser.print_help()
        return 2
    try:
        return int(args.run(args) or 0)
    except InstructoError as exc:
        print(f"instructo: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="instructo", description="Program robot manipulators by instructions.")
    commands = parser.add_subparsers(metavar="COMMAND")

    demo = commands.add_parser(
        "demo",
        help="run the paper's AlignBrick experiment on the Drake twin and write a report",
        description="Move the tall bricks 10 cm to the right of the short ones: teach one brick, save the "
        "instructions as the skill AlignBrick, apply it to the other two. Writes frames, a contact sheet "
        "and a report (Markdown and HTML).",
    )
    demo.add_argument(
        "--scene",
        default="default",
        help="the shipped cell to run its experiment on: default (the paper's AlignBrick) or tray (PlacePuck)",
    )
    demo.add_argument("--out", default="demo-output", help="where to write the report (default demo-output/)")
    demo.add_argument("--data-dir", help="data folder: graph, caches, frames (default ./.instructo)")
    demo.add_argument("--meshcat", action="store_true", help="open a live 3-D view on localhost")
    demo.add_argument("--realtime", type=float, metavar="RATE", help="pace the twin (1.0: real time)")
    demo.set_defaults(run=_run_demo)

    evaluate = commands.add_parser(
        "evaluate",
        help="run a saved skill in many seeded, randomized scenes in parallel and report its success rate",
        description="Evaluate a saved skill: make N scenes from the default scene (or --scene), every brick "
        "moved by up to --jitter-cm and turned by up to --jitter-deg (seeded, no overlaps), run the skill in "
        "each on its own twin, in worker processes or on Ray, and write DIR/evaluation.json and DIR/report.html. "
        "The success rate is also recorded on the skill in the graph.",
    )
    evaluate.add_argument("skill", nargs="?", help="a skill saved with save_last_n_tasks, e.g. AlignBrick")
    evaluate.add_argument(
        "--compare", nargs=2, metavar=("A", "B"),
        help="run two skills on the same scenes (same seed, variation, faults) and report the paired difference",
    )
    evaluate.add_argument(
        "--mapping", default="{}", metavar="JSON", help='objects to substitute, e.g. \'{"yellow": "orange"}\''
    )
    evaluate.add_argument("--scenes", type=int, default=10, metavar="N", help="how many scenes (default 10)")
    evaluate.add_argument("--workers", type=int, metavar="K", help="scenes at a time (default: the number of cores)")
    evaluate.add_argument("--seed", type=int, default=0, metavar="S", help="scene i is the same for the same seed")
    evaluate.add_argument("--jitter-cm", type=float, default=2.0, metavar="C", help="largest brick move (default 2)")
    evaluate.add_argument("--jitter-deg", type=float, default=10.0, metavar="D", help="largest brick turn (default 10)")
    evaluate.add_argument("--scene", help="the scene YAML file to perturb (default: the paper's scene)")
    evaluate.add_argument("--out", default="evaluation-output", metavar="DIR", help="where to write the report")
    evaluate.add_argument("--backend", choices=("processes", "ray"), default="processes", help="where scenes run")
    evaluate.add_argument("--ray-address", metavar="ADDR", help="a Ray cluster (default: a Ray started here)")
    evaluate.add_argument(
        "--faults",
        metavar="SPEC",
        help="make every scene's twin fail on purpose, seeded per scene: comma-separated vacuum[=S] (let go S s "
        "after each grasp, default 1), grasp=K (only the K-th grasp), locate=P (a locate misses), abort=P "
        "(a move aborts part-way), e.g. vacuum=1.5,locate=0.2",
    )
    evaluate.add_argument(
        "--camera-noise",
        default="none",
        metavar="MODEL",
        help="the camera model degrading every scene's frames, seeded per scene: none (exact frames, the default), "
        "d415 or d435 (robot/twin/camera_noise.py)",
    )
    evaluate.add_argument(
        "--friction", metavar="PCT", help="each scene's friction coefficients scaled by up to +-PCT%% (seeded)"
    )
    evaluate.add_argument(
        "--mass", metavar="PCT", help="each scene's movable objects' masses scaled by up to +-PCT%% (seeded)"
    )
    evaluate.add_argument(
        "--camera-pose-error", metavar="MM,DEG",
        help="a camera calibration error per scene: the pose the estimator believes is off by up to MM mm and "
        "DEG degrees (seeded), e.g. 5,1",
    )
    evaluate.add_argument(
        "--fresh-twins", action="store_true",
        help="build a twin, graph server and controller for every scene (slower; the default keeps them per worker)",
    )
    _graph_location_arguments(evaluate)
    evaluate.set_defaults(run=_run_evaluate)

    graph = commands.add_parser(
        "graph",
        help="run a Cypher query on the knowledge graph and print the rows",
        description="Run a Cypher query on the knowledge graph (read-only unless --write).",
    )
    graph.add_argument("query", help='e.g. "MATCH (t:Tasked) RETURN t.seq, t.signature, t.status"')
    graph.add_argument("--param", action="append", default=[], metavar="NAME=JSON", help="a query parameter")
    graph.add_argument("--write", action="store_true", help="allow the query to change the graph")
    graph.add_argument("--json", action="store_true", help="print rows as JSON lines")
    _graph_location_arguments(graph)
    graph.set_defaults(run=_run_graph)

    tree = commands.add_parser(
        "tree",
        help="export a skill's tree: BehaviorTree.CPP v4 XML (Groot2 opens it), Graphviz dot or svg",
        description="Export a skill's tree from the graph's library (a built-in one such as pickup_brick, or one "
        "saved with save_last_n_tasks): its nodes in order, each step numbered as break_before counts them.",
    )
    tree.add_argument("skill", help="the skill's name, e.g. pickup_brick or AlignBrick")
    tree.add_argument("--format", choices=("xml", "dot", "svg"), default="xml", help="what to write (default xml)")
    tree.add_argument("--out", metavar="FILE", help="write to FILE (default: print it)")
    _graph_location_arguments(tree)
    tree.set_defaults(run=_run_tree)

    serve = commands.add_parser(
        "serve",
        help="run the robot side (graph, twin, task controller) behind an HTTP and WebSocket service",
        description="Serve the robot for remote programming: a web page at /, an HTTP + WebSocket API, "
        "and the Python client instructo.connect(url, token). Binds 127.0.0.1 unless --host says otherwise.",
    )
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1; 0.0.0.0 opens it)")
    serve.add_argument("--port", type=int, default=8765, help="port (default 8765; 0 picks a free one)")
    serve.add_argument("--token", help="the token every request needs (default: made once, kept in the data folder)")
    serve.add_argument(
        "--realtime", type=float, metavar="RATE", help="pace the twin to RATE x real time (default: as fast as it can)"
    )
    serve.add_argument(
        "--meshcat", action="store_true", help="start the 3-D Meshcat view (on localhost) and link it from the page"
    )
    serve.add_argument("--scene", help="a scene YAML file for the twin (default: the paper's scene)")
    serve.add_argument(
        "--world",
        choices=("auto", "resume", "fresh"),
        default="auto",
        help="where the twin begins: the world the graph last recorded (resume), the scene file's (fresh, recorded "
        "as a reset), or resume after a crash and fresh otherwise (auto, the default)",
    )
    serve.add_argument(
        "--allow-host",
        action="append",
        default=[],
        metavar="NAME",
        help="also answer requests for this Host name (robot.lan, or robot.lan:8443 behind a proxy); repeatable. "
        "Bound to loopback, only localhost, 127.0.0.1 and [::1] are answered otherwise (DNS rebinding)",
    )
    serve.add_argument(
        "--robot", default="twin", help="'twin' (default: started here) or 'ros2:NS', a ROS 2 robot, e.g. ros2:/panda"
    )
    _graph_location_arguments(serve)
    serve.set_defaults(run=_run_serve)

    ros2_twin = commands.add_parser(
        "ros2-twin",
        help="run the Drake twin as a ROS 2 node (actions, topics, camera, snapshot and restore services)",
        description="Serve the twin under a ROS 2 namespace: actions NS/move_tip, NS/suction, NS/locate; topics "
        "NS/joint_states, NS/tip_pose, NS/vacuum, NS/objects and NS/camera/...; services NS/describe, NS/snapshot, "
        "NS/restore, NS/stop. Drive it with Session(robot='ros2:NS') or `instructo serve --robot ros2:NS`. "
        "Discovery stays on this machine unless ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise. Ctrl-C stops it.",
    )
    ros2_twin.add_argument("--namespace", default="/panda", help="the ROS 2 namespace (default /panda)")
    ros2_twin.add_argument("--scene", help="a scene YAML file (default: the paper's scene)")
    ros2_twin.add_argument("--meshcat", action="store_true", help="open a live 3-D view on localhost")
    ros2_twin.add_argument("--realtime", type=float, metavar="RATE", help="pace the twin (1.0: real time)")
    ros2_twin.add_argument(
        "--camera-rate", type=float, default=1.0, metavar="HZ", help="most camera images per second (default 1)"
    )
    ros2_twin.add_argument(
        "--no-locate",
        dest="locate",
        action="store_false",
        help="serve no NS/locate (`instructo perception-node` serves it from the camera's topics)",
    )
    ros2_twin.add_argument("--data-dir", help="data folder for the model cache (default ./.instructo)")
    ros2_twin.set_defaults(run=_run_ros2_twin)
    _calibrate_arguments(commands)

    perception = commands.add_parser(
        "perception-node",
        help="serve the ROS 2 contract's NS/locate (and NS/objects) from a camera driver's topics",
        description="Locate objects in a RealSense's frames (realsense2_camera with align_depth.enable:=true): "
        "subscribes to NS/camera/color/image_raw, NS/camera/aligned_depth_to_color/image_raw (16UC1 mm) and "
        "NS/camera/color/camera_info (names relative to NS unless they start with /), and the robot driver's "
        "NS/vacuum and NS/tip_pose; serves the action NS/locate and publishes NS/objects. The objects come "
        "from --scene (or the graph, --objects graph), the camera's pose X_WC from its calibration (--calibration, "
        "or the file the scene's camera entry names). "
        "Beside the robot's own driver, Session(robot='ros2:NS') then works as on the twin. Ctrl-C stops it.",
    )
    perception.add_argument("--namespace", default="/panda", help="the ROS 2 namespace (default /panda)")
    perception.add_argument(
        "--scene", help="the cell's scene file: objects, fixtures, camera pose (default: the paper's scene)"
    )
    perception.add_argument(
        "--calibration",
        metavar="FILE",
        help="the camera's pose X_WC from this calibration file (`instructo calibrate-camera`'s); default: the "
        "one the scene's camera entry names, else that entry's position and target",
    )
    perception.add_argument(
        "--objects",
        choices=("scene", "graph"),
        default="scene",
        help="the objects to look for: the scene's movable ones (default) or the graph's (--graph / --data-dir)",
    )
    perception.add_argument("--color-topic", default="camera/color/image_raw", help="rgb8 or bgr8 color images")
    perception.add_argument(
        "--depth-topic",
        default="camera/aligned_depth_to_color/image_raw",
        help="depth aligned to color: 16UC1 mm or 32FC1 m (the twin's node: camera/depth/image_raw)",
    )
    perception.add_argument("--info-topic", default="camera/color/camera_info", help="the color stream's intrinsics")
    perception.add_argument(
        "--qos",
        choices=("reliable", "best_effort"),
        default="reliable",
        help="the camera topics' reliability: reliable (realsense2_camera's default) or best_effort "
        "(a driver started with color_qos:=SENSOR_DATA depth_qos:=SENSOR_DATA)",
    )
    perception.add_argument(
        "--depth-noise",
        choices=("none", "d415", "d435"),
        default="none",
        help="the stereo camera's depth error model (Intel's z^2 formula, its baseline): the estimator's "
        "tolerances follow from it; none: exact depth (default)",
    )
    perception.add_argument(
        "--frames",
        type=int,
        metavar="N",
        help="frames received after each goal, averaged for it (default 1; 10 with --depth-noise)",
    )
    perception.add_argument(
        "--frame-timeout",
        type=float,
        default=3.0,
        metavar="S",
        help="how long a goal waits for its frames (default 3 s)",
    )
    perception.add_argument(
        "--no-objects",
        dest="publish_objects",
        action="store_false",
        help="do not publish NS/objects (beside `instructo ros2-twin`, which publishes its own)",
    )
    _graph_location_arguments(perception)
    perception.set_defaults(run=_run_perception_node)

    camera = commands.add_parser(
        "camera-publisher",
        help="publish the twin's workspace camera on RealSense topic names (to try perception-node without a camera)",
        description="Render the scene's workspace camera in the Drake twin and publish its frames as "
        "realsense2_camera does: NS/camera/color/image_raw (rgb8), NS/camera/aligned_depth_to_color/image_raw "
        "(16UC1 mm), NS/camera/color/camera_info. Prints the objects' true poses first, as one JSON line.",
    )
    camera.add_argument("--namespace", default="/panda", help="the ROS 2 namespace (default /panda)")
    camera.add_argument("--scene", help="a scene YAML file (default: the paper's scene)")
    camera.add_argument("--rate", type=float, default=10.0, metavar="HZ", help="frames per second (default 10)")
    camera.add_argument(
        "--camera-noise",
        choices=("none", "d415", "d435"),
        help="degrade each frame as that camera would (default: the scene's camera entry, whose default is none)",
    )
    camera.add_argument("--data-dir", help="data folder for the model cache (default ./.instructo)")
    camera.set_defaults(run=_run_camera_publisher)
    return parser


def _calibrate_arguments(commands: Any) -> None:
    calibrate = commands.add_parser(
        "calibrate-camera",
        help="find the workspace camera's pose X_WC from a marker board on the tool; write the scene's calibration",
        description="The robot carries a marker board on its tool (the twin mounts one) to a few poses in front "
        "of the camera; the camera's pose that best explains the board's corners in every view is written, with "
        "its residual, to the calibration file the scene's camera entry names (camera: {calibration: FILE}) or "
        "to --output. Perception then takes the camera's pose from that file. See docs/calibration.md.",
    )
    calibrate.add_argument("--scene", help="the scene file (or a shipped cell's name); default: the paper's scene")
    calibrate.add_argument("--output", help="where to write the calibration (default: the file the scene names)")
    calibrate.add_argument("--poses", type=int, default=8, help="how many tool poses to look from (2-12, default 8)")
    calibrate.add_argument(
        "--robot", default="twin", help="'twin' (default: started here, with the board on its tool) or 'ros2:NS'"
    )
    calibrate.add_argument("--board-image", metavar="PNG", help="also write the board to print (4000 px per metre)")
    calibrate.set_defaults(run=_run_calibrate)


def _run_calibrate(args: argparse.Namespace) -> int:
    from pathlib import Path

    import numpy as np

    from instructo.robot.calibration import (
        DEFAULT_MOUNT,
        calibrate_camera,
        calibration_poses,
        pinhole,
        write_board_image,
    )
    from instructo.robot.interface import Robot
    from instructo.robot.twin import DrakeTwin, TwinConfig
    from instructo.robot.twin.camera import X_WC_looking_at
    from instructo.robot.twin.scene import load_scene

    scene = load_scene(args.scene)
    camera = scene.camera
    output = Path(args.output) if args.output else camera.calibration
    if output is None:
        raise _usage(
            f"scene {scene.name!r} names no calibration file: add `calibration: camera-calibration.yaml` to its "
            "camera entry (a file beside the scene), or give --output FILE"
        )
    if args.board_image:
        write_board_image(args.board_image)
    before = camera.calibrated or Pose.from_rigid_transform(
        X_WC_looking_at(np.array(camera.position), np.array(camera.target))
    )
    robot: Robot
    if args.robot == "twin":
        robot = DrakeTwin(TwinConfig(scene=args.scene, calibration_board=DEFAULT_MOUNT))
    elif args.robot.startswith("ros2:"):
        from instructo.robot.ros2 import robot_from_spec

        robot = robot_from_spec(args.robot)
    else:
        raise _usage(f"--robot must be 'twin' or 'ros2:NAMESPACE', not {args.robot!r}")
    try:
        intrinsics = pinhole(camera.width, camera.height, camera.fov_y)
        result = calibrate_camera(robot, intrinsics, calibration_poses(camera.position, args.poses))
    finally:
        robot.close()
    result.write(output)
    moved = result.X_WC.distance_to(before) * 100
    turned = math.degrees(result.X_WC.angle_to(before))
    print(result.summary())
    print(f"{moved:.2f} cm and {turned:.2f} deg from the pose perception used before; written to {output}")
    return 0


def _graph_location_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data-dir", help="data folder of the embedded graph (default ./.instructo)")
    parser.add_argument("--graph", help="external graph URL, e.g. falkordb://host:6379/instructo")


def _run_demo(args: argparse.Namespace) -> int:
    from instructo.api.session import Session
    from instructo.demo import EXPERIMENTS, run_experiment, write_report

    experiment = EXPERIMENTS.get(args.scene)
    if experiment is None:
        raise _usage(f"--scene {args.scene!r}: the shipped cells with a demo are {', '.join(EXPERIMENTS)}")
    print("Starting the twin and the knowledge graph (the first run converts the Panda model) ...")
    # The demo starts from its cell's scene whatever the graph last recorded (a reset, recorded).
    scene = None if experiment.name == "default" else experiment.name
    with Session(
        data_dir=args.data_dir, scene=scene, meshcat=args.meshcat, realtime=args.realtime, world="fresh"
    ) as session:
        if session.meshcat_url:
            print(f"3-D view: {session.meshcat_url}")
        run = run_experiment(session, experiment)
    paths = write_report(run, args.out)
    for brick in run.bricks:
        verdict = "ok" if brick.ok else "MISSED"
        tilt = math.degrees(brick.tilt)
        print(f"  {brick.name:11s} {brick.error * 100:5.2f} cm from its goal, tilt {tilt:4.1f} deg: {verdict}")
    print(f"Report: {paths['html']} (and {paths['markdown'].name}, {paths['contact_sheet'].name})")
    verdict = "Done" if run.ok else "FAILED"
    print(f"{verdict}: {run.wall_time:.0f} s wall time, real-time factor {run.real_time_factor:.2f}")
    return 0 if run.ok else 1


def _run_evaluate(args: argparse.Namespace) -> int:
    from instructo.evaluate import Variation, compare, evaluate, parse_camera_pose_error, parse_faults, parse_percent

    if (args.skill is None) == (args.compare is None):
        raise _usage("give a skill to evaluate, or --compare A B (not both)")
    try:
        mapping = json.loads(args.mapping)
    except json.JSONDecodeError as exc:
        raise _usage(f"--mapping takes a JSON object, {{old: new}}: {exc}") from None
    if not isinstance(mapping, dict):
        raise _usage(f"--mapping takes a JSON object, {{old: new}}, got {args.mapping!r}")
    faults = parse_faults(args.faults) if args.faults is not None else None
    offset, turn = parse_camera_pose_error(args.camera_pose_error) if args.camera_pose_error else (0.0, 0.0)
    variation = Variation(
        friction=parse_percent(args.friction, "--friction") if args.friction is not None else 0.0,
        mass=parse_percent(args.mass, "--mass") if args.mass is not None else 0.0,
        camera_offset=offset,
        camera_turn=turn,
    )
    options = {
        "scenes": args.scenes,
        "workers": args.workers,
        "seed": args.seed,
        "jitter": args.jitter_cm / 100.0,
        "turn": math.radians(args.jitter_deg),
        "data_dir": args.data_dir,
        "graph": args.graph,
        "scene": args.scene,
        "out": args.out,
        "backend": args.backend,
        "ray_address": args.ray_address,
        "faults": faults,
        "camera_noise": args.camera_noise,
        "variation": variation if variation.any else None,
        "reuse": not args.fresh_twins,
    }
    if args.compare is not None:
        a, b = args.compare
        print(f"Comparing {a} and {b} {json.dumps(mapping)} on the same {args.scenes} scenes on {args.backend} ...")
        comparison = compare(a, b, mapping, **options)
        for name, side in (("A", comparison["a"]), ("B", comparison["b"])):
            low, high = side["success_interval"]
            print(
                f"  {name} {side['skill']}: {side['succeeded']}/{side['scenes']} succeeded "
                f"(success rate {side['success_rate']:.2f}, 95% CI {low:.2f}-{high:.2f}); report {side['report']}"
            )
        paired = comparison["paired"]
        print(
            f"Paired difference A - B: {paired['difference']:+.2f} over {paired['scenes']} scenes "
            f"(only A succeeded in {paired['only_a']}, only B in {paired['only_b']}, both {paired['both']}, "
            f"neither {paired['neither']}; McNemar exact p = {paired['p_value']:.3f})"
        )
        print(f"Comparison: {comparison['path']}")
        return 0
    print(f"Evaluating {args.skill} {json.dumps(mapping)} in {args.scenes} scenes on {args.backend} ...")
    result = evaluate(args.skill, mapping, **options)
    for scene in result["per_scene"]:
        errors = scene.get("errors", {})
        detail = ""
        if errors.get("position_cm") is not None:
            detail = (
                f"{errors['position_cm']:.2f} cm, tilt {errors['angle_deg']:.1f} deg "
                f"(yaw {errors['yaw_change_deg']:+.1f} deg, not judged)"
            )
        print(f"  scene {scene['index']:3d}: {scene['status']:9s} {detail} {scene['reason']}".rstrip())
    low, high = result["success_interval"]
    print(
        f"{args.skill}: {result['succeeded']}/{result['scenes']} scenes succeeded "
        f"(success rate {result['success_rate']:.2f}, 95% CI {low:.2f}-{high:.2f}); "
        f"{result['scenes_per_minute']:.2f} scenes per minute with {result['workers']} workers on {result['backend']}"
    )
    print(f"Report: {result['report']} (and evaluation.json)")
    return 0


def _run_graph(args: argparse.Namespace) -> int:
    from instructo.kg import open_store

    params = {}
    for item in args.param:
        name, sep, value = item.partition("=")
        if not sep:
            raise _usage(f"--param takes NAME=JSON, got {item!r}")
        try:
            params[name] = json.loads(value)
        except json.JSONDecodeError:
            params[name] = value  # a bare string
    with open_store(args.graph, data_dir=args.data_dir) as store:
        result = store.cypher(args.query, params, write=args.write)
    if args.json:
        for row in result.rows:
            print(json.dumps(dict(zip(result.columns, row, strict=False)), default=str))
    else:
        print(format_table(result.columns, result.rows))
    return 0


def _run_tree(args: argparse.Namespace) -> int:
    from pathlib import Path

    from instructo.kg import open_store
    from instructo.skills.export import export

    with open_store(args.graph, data_dir=args.data_dir) as store:
        skill = store.skill(args.skill)
        if skill is None or not skill.children:
            stepped = sorted(s.name for s in store.library() if s.children)
            raise _usage(f"no skill named {args.skill!r} with a tree of steps; skills with one: {', '.join(stepped)}")
    text = export(skill, args.format)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"wrote {args.out} ({args.format}, {skill.name})")
    else:
        sys.stdout.write(text)
    return 0


def _run_serve(args: argparse.Namespace) -> int:
    import logging

    from instructo.server import serve

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    serve(
        host=args.host,
        port=args.port,
        data_dir=args.data_dir,
        token=args.token,
        graph=args.graph,
        realtime=args.realtime,
        meshcat=args.meshcat,
        scene=args.scene,
        allow_hosts=args.allow_host,
        robot=args.robot,
        world=args.world,
    )
    return 0


def _run_ros2_twin(args: argparse.Namespace) -> int:
    import logging
    import os
    from pathlib import Path

    from instructo.kg.connect import default_data_dir
    from instructo.robot.ros2 import serve_twin

    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    print("Starting the twin (the first run converts the Panda model) ...", flush=True)
    serve_twin(
        args.namespace,
        scene=args.scene,
        meshcat=args.meshcat,
        cache_dir=os.environ.get("INSTRUCTO_CACHE") or data_dir / "cache",  # as a Session's twin
        realtime=args.realtime,
        camera_rate=args.camera_rate,
        locate=args.locate,
        ready=lambda ns: print(f"Serving the twin on ROS 2 under {ns} (Ctrl-C stops)", flush=True),
    )
    return 0


def _run_perception_node(args: argparse.Namespace) -> int:
    import logging

    from instructo.robot.ros2 import require_ros2

    require_ros2()
    from instructo.robot.ros2.perception_node import CameraTopics
    from instructo.robot.ros2.serve import perceiver_for_scene, serve_perception
    from instructo.robot.twin.config import NOISY_LOCATE_FRAMES

    objects = None
    if args.objects == "graph":
        from instructo.kg import open_store

        with open_store(args.graph, data_dir=args.data_dir) as store:
            objects = list(store.objects())
        if not objects:
            raise _usage("--objects graph: the graph has no objects (run a session on the cell first, or use --scene)")
    perceiver, X_WC = perceiver_for_scene(args.scene, objects, args.calibration)
    depth_noise = None
    if args.depth_noise != "none":
        from instructo.robot.twin.camera_noise import CAMERA_NOISE

        depth_noise = CAMERA_NOISE[args.depth_noise].depth
    frames = args.frames if args.frames is not None else (1 if depth_noise is None else NOISY_LOCATE_FRAMES)
    if frames < 1:
        raise _usage(f"--frames takes a count of at least 1, got {frames}")
    topics = CameraTopics(color=args.color_topic, depth=args.depth_topic, info=args.info_topic, qos=args.qos)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    names = ", ".join(perceiver.names)
    serve_perception(
        perceiver,
        X_WC,
        args.namespace,
        topics=topics,
        frames=frames,
        frame_timeout=args.frame_timeout,
        depth_noise=depth_noise,
        publish_objects=args.publish_objects,
        ready=lambda ns: print(f"Serving locate on ROS 2 under {ns} for {names} (Ctrl-C stops)", flush=True),
    )
    return 0


def _run_camera_publisher(args: argparse.Namespace) -> int:
    import logging
    import os
    from pathlib import Path

    from instructo.kg.connect import default_data_dir
    from instructo.robot.ros2 import require_ros2

    require_ros2()
    from instructo.robot.ros2.serve import serve_camera
    from instructo.robot.twin import DrakeTwin, TwinConfig

    if args.rate <= 0:
        raise _usage(f"--rate takes a positive number of frames per second, got {args.rate}")
    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    print("Starting the twin (the first run converts the Panda model) ...", flush=True)
    cache = os.environ.get("INSTRUCTO_CACHE") or data_dir / "cache"
    config = TwinConfig(scene=args.scene, cache_dir=cache, camera_noise=args.camera_noise)
    with DrakeTwin(config) as twin:
        truth = {o.name: o.pose.to_dict() for o in twin.observe().objects}
        print(json.dumps({"ground_truth": truth}), flush=True)
        serve_camera(
            twin.rgbd_frame,
            args.namespace,
            rate=args.rate,
            ready=lambda ns: print(f"Publishing the twin's camera on ROS 2 under {ns} (Ctrl-C stops)", flush=True),
        )
    return 0


def format_table(columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """Query rows as an aligned text table, with their count."""
    from instructo.api.results import format_rows

    records = [dict(zip(columns, row, strict=False)) for row in rows]
    return format_rows(records, columns, cell=_cell, footer=f"({len(rows)} row{'s' if len(rows) != 1 else ''})")


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, dict | list):
        return json.dumps(value, default=str)
    return str(value)


def _usage(message: str) -> InstructoError:
    from instructo.errors import ValidationError

    return ValidationError(message)


if __name__ == "__main__":
    sys.exit(main())
