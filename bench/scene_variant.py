#!/usr/bin/python3
"""A mosaic scene that no shipped file holds, made from a shipped one for a seed.

The table, with everything on it and the person standing at it, is moved and turned; a low barrier stands
on the table between the robot's supply rows and the mosaic, so that a carried cube rises over it; and
distractor cubes, of a colour no slot asks for, lie at the table's ends. The same seed gives the same
scene. The result is a tandem.v1.Scene in the protobuf JSON mapping.

Usage: /usr/bin/python3 bench/scene_variant.py BASE.json SEED > OUT.json
"""

import copy
import json
import math
import random
import sys

TABLE_CENTRE = (0.0, 0.55)
TABLE_TOP_Z = 0.75
# How far the table moves and turns. It stays clear of the robot's track (y <= 0.12): turned by 3 degrees
# its corner nearest the track drops 0.047 m, which the move away from the robot makes up.
SHIFT_X = (-0.10, 0.10)
SHIFT_Y = (0.04, 0.06)
TURN_DEG = (-3.0, 3.0)
# The barrier: a wall along x, in the gap between the robot's nearest supply row and the mosaic.
BARRIER_HALF_LENGTH = 0.30
BARRIER_THICKNESS = 0.02
BARRIER_HEIGHT = 0.06
DISTRACTOR_COLOUR = "green"
DISTRACTOR_XY = ((-0.80, 0.30), (0.80, 0.30), (-0.80, 0.80), (0.80, 0.80))
CUBE_SIDE = 0.05
MIN_GAP = 0.01


def compose_yaw(orientation, angle):
    """The orientation turned by `angle` about the cell's z axis (q_turn * q)."""
    c, s = math.cos(angle / 2), math.sin(angle / 2)
    x, y, z, w = (orientation.get(k, 0.0) for k in ("x", "y", "z", "w"))
    return {"x": c * x - s * y, "y": c * y + s * x, "z": c * z + s * w, "w": c * w - s * z}


def barrier_y(scene):
    """The middle of the widest free band in y, behind the robot's rows and before the mosaic, along the
    barrier's length; None when no band fits it with MIN_GAP either side."""
    half = CUBE_SIDE / 2
    near = [p for p in (o["pose"]["position"] for o in scene.get("objects", []) + scene.get("slots", []))
            if abs(p["x"]) < BARRIER_HALF_LENGTH + half + MIN_GAP]
    robot_rows = max(p["y"] for p in near if p["y"] < 0.40)
    mosaic = min(p["y"] for p in (s["pose"]["position"] for s in scene["slots"]))
    low, high = robot_rows + half + MIN_GAP, mosaic - half - MIN_GAP
    if high - low < BARRIER_THICKNESS:
        return None
    return (low + high) / 2


def variant(base, seed):
    rng = random.Random(seed)
    dx, dy = rng.uniform(*SHIFT_X), rng.uniform(*SHIFT_Y)
    turn = math.radians(rng.uniform(*TURN_DEG))
    scene = copy.deepcopy(base)
    scene["name"] = f"{base['name']}-variant-{seed}"
    y = barrier_y(scene)
    if y is None:
        raise SystemExit(f"{base['name']}: no room for the barrier between the robot's rows and the mosaic")
    scene["obstacles"].append({
        "id": "barrier",
        "shape": {"box": {"size": {"x": 2 * BARRIER_HALF_LENGTH, "y": BARRIER_THICKNESS, "z": BARRIER_HEIGHT}}},
        "pose": {"position": {"x": 0.0, "y": y, "z": TABLE_TOP_Z + BARRIER_HEIGHT / 2},
                 "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
    })
    for number, (x, yy) in enumerate(DISTRACTOR_XY, start=1):
        scene["objects"].append({
            "id": f"cube-{DISTRACTOR_COLOUR}-{number:02d}", "kind": "OBJECT_KIND_CUBE",
            "tags": {"color": DISTRACTOR_COLOUR},
            "pose": {"position": {"x": x, "y": yy, "z": TABLE_TOP_Z + CUBE_SIDE / 2},
                     "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
            "size": {"x": CUBE_SIDE, "y": CUBE_SIDE, "z": CUBE_SIDE}, "state": "OBJECT_STATE_FREE",
        })

    def move(pose):
        p = pose["position"]
        rx, ry = p["x"] - TABLE_CENTRE[0], p["y"] - TABLE_CENTRE[1]
        c, s = math.cos(turn), math.sin(turn)
        p["x"] = round(TABLE_CENTRE[0] + c * rx - s * ry + dx, 6)
        p["y"] = round(TABLE_CENTRE[1] + s * rx + c * ry + dy, 6)
        pose["orientation"] = compose_yaw(pose.get("orientation", {"w": 1.0}), turn)

    for obstacle in scene["obstacles"]:
        if obstacle["id"] != "track":  # the robot's track is bolted to the floor; the table and all on it move
            move(obstacle["pose"])
    for entity in scene["objects"] + scene["slots"]:
        move(entity["pose"])
    move(scene["human"]["pose"])
    return scene


def main(argv):
    if len(argv) != 3:
        sys.exit(__doc__.splitlines()[-1])
    with open(argv[1]) as f:
        base = json.load(f)
    json.dump(variant(base, int(argv[2])), sys.stdout, indent=2)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main(sys.argv)
