#!/usr/bin/python3
"""Generates the cell layout and the mosaic scene files of Tandem.

Each output file is a tandem.v1.Scene in the protobuf JSON mapping. Frame: the cell frame of
proto/tandem/v1/scene.proto (metres; x along the robot's linear track, y from the robot towards the
human, z up from the floor). robotBase is the origin of the robot's linear track, along which the UR5's
base slides in x within [-0.75, 0.75]. The output is deterministic: same input, same bytes.

Usage: /usr/bin/python3 data/generate_scenes.py [--mosaics PATH] [--out DIR]
"""

import argparse
import json
import math
import pathlib
import sys

REPO_ROOT = pathlib.Path(__file__).resolve().parent.parent
DEFAULT_MOSAICS = REPO_ROOT.parent / "shared" / "reference" / "mosaics.json"
DEFAULT_OUT = REPO_ROOT / "data"

# The mosaic whose supply is "all cubes": the -all-cubes variants of the smaller mosaics use its counts.
FULL_MOSAIC = "mosaic-50"
ALL_CUBES_VARIANTS = ("mosaic-4", "mosaic-9", "mosaic-16")

DECIMALS = 4
# Geometric comparisons allow for float rounding, e.g. 0.06 pitch minus 0.05 cube is not exactly 0.01.
EPS = 1e-9

TABLE_TOP_Z = 0.75
TABLE_X = (-0.9, 0.9)
TABLE_Y = (0.15, 0.95)
TRACK_X = (-0.9, 0.9)
TRACK_Y = (-0.12, 0.12)

ROBOT_JOINTS = ("track_joint", "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
ROBOT_HOME = (0.0, 0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0)

HUMAN_POSITION = (0.0, 1.25, 0.0)

# Speed-and-separation monitoring, the defaults of the core's model::SeparationMonitoring: held within
# 0.05 m of the human, slowed from 0.30 m, to a tenth of full speed at the protective distance.
SEPARATION_MONITORING = {"protectiveDistanceM": 0.05, "slowdownDistanceM": 0.30, "reducedSpeedFraction": 0.1}

CUBE_SIDE = 0.05
CUBE_CENTRE_Z = TABLE_TOP_Z + CUBE_SIDE / 2
MIN_GAP = 0.01

SLOT_PITCH = 0.06
MOSAIC_CENTRE = (0.0, 0.55)

# Supply zones, chosen by a colour's allocation so that each worker finds its cubes within reach:
# robot-only cubes in rows next to the robot, human-only cubes in rows next to the human, shared
# cubes in two blocks beside the mosaic that both can reach.
ROW_PITCH_X = 0.07
ROW_CAPACITY = 12
ROBOT_ROWS_Y = (0.26, 0.33)  # nearest the robot first
HUMAN_ROWS_Y = (0.86, 0.79)  # nearest the human first
SHARED_BLOCK_INNER_X = 0.40
SHARED_BLOCK_PITCH_X = 0.07
SHARED_BLOCK_Y = tuple(0.43 + 0.06 * i for i in range(5))

# The cluttered cell beside the open one (mosaic-50-cluttered): what stands between the supply and the
# mosaic, so that the joint-space nearest goal is often blocked or far from the cheapest one. Boxes as
# (id, x range, y range, z range above the table top).
CLUTTER_POST_SIDE = 0.03
CLUTTER_POST_HEIGHT = 0.15  # the wrist of a top grasp passes above them, a carried cube must rise over
CLUTTER_POSTS_Y = 0.345  # midway between the robot's supply row and the mosaic's first row
CLUTTER_POSTS_X = (-0.2, 0.0, 0.2)
CLUTTER_BARS = (
    # A low bar joining the left and the middle post: a carried cube must rise over it or go through the
    # gap on the right.
    ("bar", (-0.185, -0.015), (0.335, 0.355), (0.04, 0.06)),
)
CLUTTER_MIN_GAP = 0.02  # horizontal gap from clutter to any cube or slot footprint

# The two-sided cell (mosaic-50-two-sided), laid out as a ShareWork-style cell is: the shared table in
# front, where the human works, and the robot's own supply behind its track and at both ends of it, in
# bins. The robot's cubes (orange) then lie on three sides of it, so that the cube nearest the tool is
# often not the one nearest in joint space: behind the robot is a half turn of the arm away, the end of the
# track a slide and a quarter turn. Tables as (id, x range, y range); every one is TABLE_TOP_Z high.
TWO_SIDED_TABLES = (
    ("rear-table", (-0.9, 0.9), (-0.60, -0.18)),
    ("end-table-left", (-1.30, -0.95), (-0.25, 0.25)),
    ("end-table-right", (0.95, 1.30), (-0.25, 0.25)),
)
# Bins: walls BIN_WALL_HEIGHT high, BIN_WALL_THICKNESS thick, standing BIN_CLEARANCE from the centre of
# every cube they hold in x and y: the open gripper's palm (0.11 x 0.075 m, 7.5 cm above the table at a
# grasp) then fits inside in any of its four yaws, with the 1 cm safety margin and the sweep allowance.
# The walls are twice a cube's height: a cube carried out of the retreat pose (7 cm up) must rise over
# them. Each bin as (id, centre x, centre y, axis of its row of cubes, count).
BIN_WALL_HEIGHT = 0.10
BIN_WALL_THICKNESS = 0.01
BIN_CLEARANCE = 0.08
BIN_PITCH = 0.07
TWO_SIDED_BINS = (
    ("bin-rear-left", -0.45, -0.36, "x", 3),
    ("bin-rear-right", 0.45, -0.36, "x", 3),
    ("bin-end-left", -1.125, 0.0, "y", 3),
    ("bin-end-right", 1.125, 0.0, "y", 2),
)
TWO_SIDED_BIN_COLOUR = "orange"  # the robot-only colour: its supply is the robot's side of the cell

SQRT_HALF = math.sqrt(0.5)  # written at full precision so the quaternion's norm is 1 within 1e-9


class LayoutError(Exception):
    """The generated layout breaks one of its invariants."""


def require(condition, message):
    """Fails loudly, with the offending values in the message, when a layout invariant is broken."""
    if not condition:
        raise LayoutError(message)


def num(value):
    """Rounds a length to DECIMALS places; adding 0.0 turns -0.0 into 0.0."""
    return round(value, DECIMALS) + 0.0


def vector3(x, y, z):
    return {"x": num(x), "y": num(y), "z": num(z)}


def quaternion(x, y, z, w):
    # Not rounded: a unit quaternion needs more than DECIMALS places to stay unit.
    return {"x": x + 0.0, "y": y + 0.0, "z": z + 0.0, "w": w + 0.0}


IDENTITY = (0.0, 0.0, 0.0, 1.0)


def pose(position, orientation=IDENTITY):
    return {"position": vector3(*position), "orientation": quaternion(*orientation)}


def box_obstacle(obstacle_id, x_range, y_range, z_range):
    lows, highs = zip(x_range, y_range, z_range)
    centre = [(lo + hi) / 2 for lo, hi in zip(lows, highs)]
    size = [hi - lo for lo, hi in zip(lows, highs)]
    return {"id": obstacle_id, "shape": {"box": {"size": vector3(*size)}}, "pose": pose(centre)}


def cell_layout():
    """The fixed part of every scene, in Scene field order: robotBase, obstacles, robot, human,
    separationMonitoring."""
    human_facing_minus_y = (0.0, 0.0, -SQRT_HALF, SQRT_HALF)  # z-rotation by -90 degrees
    return {
        "robotBase": pose((0.0, 0.0, TABLE_TOP_Z)),
        "obstacles": [
            box_obstacle("table", TABLE_X, TABLE_Y, (0.0, TABLE_TOP_Z)),
            box_obstacle("track", TRACK_X, TRACK_Y, (0.0, TABLE_TOP_Z)),
        ],
        "robot": {"jointNames": list(ROBOT_JOINTS), "positions": [num(p) for p in ROBOT_HOME]},
        "human": {"pose": pose(HUMAN_POSITION, human_facing_minus_y)},
        "separationMonitoring": dict(SEPARATION_MONITORING),
    }


def cluttered_layout():
    """cell_layout() with the clutter of CLUTTER_* added after the table and the track."""
    layout = cell_layout()
    half = CLUTTER_POST_SIDE / 2
    posts = [(f"post-{i + 1}", (x - half, x + half), (CLUTTER_POSTS_Y - half, CLUTTER_POSTS_Y + half),
              (0.0, CLUTTER_POST_HEIGHT)) for i, x in enumerate(CLUTTER_POSTS_X)]
    for obstacle_id, x_range, y_range, z_range in posts + list(CLUTTER_BARS):
        z = (TABLE_TOP_Z + z_range[0], TABLE_TOP_Z + z_range[1])
        layout["obstacles"].append(box_obstacle(obstacle_id, x_range, y_range, z))
    return layout


def bin_cube_positions(bin_spec):
    """Centres (x, y) of the cubes of one bin, in a row along its axis, centred on the bin."""
    _, cx, cy, axis, count = bin_spec
    offsets = [BIN_PITCH * (i - (count - 1) / 2) for i in range(count)]
    return [(cx + o, cy) if axis == "x" else (cx, cy + o) for o in offsets]


def bin_walls(bin_spec):
    """The four walls of a bin as (id, x range, y range, z range above the table top)."""
    bin_id = bin_spec[0]
    xs, ys = zip(*bin_cube_positions(bin_spec))
    x_lo, x_hi = min(xs) - BIN_CLEARANCE, max(xs) + BIN_CLEARANCE
    y_lo, y_hi = min(ys) - BIN_CLEARANCE, max(ys) + BIN_CLEARANCE
    t, z = BIN_WALL_THICKNESS, (0.0, BIN_WALL_HEIGHT)
    return [
        (f"{bin_id}-wall-x-lo", (x_lo - t, x_lo), (y_lo - t, y_hi + t), z),
        (f"{bin_id}-wall-x-hi", (x_hi, x_hi + t), (y_lo - t, y_hi + t), z),
        (f"{bin_id}-wall-y-lo", (x_lo, x_hi), (y_lo - t, y_lo), z),
        (f"{bin_id}-wall-y-hi", (x_lo, x_hi), (y_hi, y_hi + t), z),
    ]


def two_sided_layout():
    """cell_layout() with the rear and end tables and the robot's bins on them."""
    layout = cell_layout()
    for table_id, x_range, y_range in TWO_SIDED_TABLES:
        layout["obstacles"].append(box_obstacle(table_id, x_range, y_range, (0.0, TABLE_TOP_Z)))
    for bin_spec in TWO_SIDED_BINS:
        for wall_id, x_range, y_range, z_range in bin_walls(bin_spec):
            z = (TABLE_TOP_Z + z_range[0], TABLE_TOP_Z + z_range[1])
            layout["obstacles"].append(box_obstacle(wall_id, x_range, y_range, z))
    return layout


def two_sided_scene(name, mosaic_name, mosaic, counts, allocation):
    """mosaic_scene() on the two-sided cell: the robot-only colour in the bins, the others as in the open
    cell."""
    layout = two_sided_layout()
    bin_positions = [xy for bin_spec in TWO_SIDED_BINS for xy in bin_cube_positions(bin_spec)]
    require(tuple(allocation.get(TWO_SIDED_BIN_COLOUR, ())) == ("robot",),
            f"{name}: the bins hold {TWO_SIDED_BIN_COLOUR}, which is not robot-only")
    require(len(bin_positions) == counts[TWO_SIDED_BIN_COLOUR],
            f"{name}: {len(bin_positions)} bin places for {counts[TWO_SIDED_BIN_COLOUR]} {TWO_SIDED_BIN_COLOUR} cubes")
    objects = [o for o in supply_objects(counts, allocation) if o["tags"]["color"] != TWO_SIDED_BIN_COLOUR]
    for number, xy in enumerate(bin_positions, start=1):
        objects.append(free_cube(TWO_SIDED_BIN_COLOUR, number, xy))
    objects.sort(key=lambda o: o["id"])
    slots = mosaic_slots(mosaic_name, mosaic)
    tables = [("table", TABLE_X, TABLE_Y)] + list(TWO_SIDED_TABLES)
    check_cubes(name, objects)
    check_clearances(name, objects, slots, tables)
    check_supply_covers(name, objects, slots)
    check_bins(name, objects)
    return scene(name, layout, objects, slots)


def check_bins(name, objects):
    """Every cube of the bins' colour lies in a bin, BIN_CLEARANCE from its walls, and no other cube does."""
    for o in objects:
        x, y = footprint_xy(o)
        inside = []
        for bin_spec in TWO_SIDED_BINS:
            xs, ys = zip(*bin_cube_positions(bin_spec))
            if (min(xs) - BIN_CLEARANCE + EPS < x < max(xs) + BIN_CLEARANCE - EPS and
                    min(ys) - BIN_CLEARANCE + EPS < y < max(ys) + BIN_CLEARANCE - EPS):
                inside.append(bin_spec[0])
                require(min(x - min(xs), max(xs) - x, y - min(ys), max(ys) - y) >= -EPS,
                        f"{name}: {o['id']} lies outside the rows of {bin_spec[0]}")
        in_bin = o["tags"]["color"] == TWO_SIDED_BIN_COLOUR
        require(len(inside) == (1 if in_bin else 0),
                f"{name}: {o['id']} lies in bins {inside}")


def check_clutter(name, layout, objects, slots):
    """Clutter stands on or over the table, CLUTTER_MIN_GAP clear of every cube and slot footprint."""
    half = CUBE_SIDE / 2
    for obstacle in layout["obstacles"][2:]:
        size = obstacle["shape"]["box"]["size"]
        centre = obstacle["pose"]["position"]
        lo = (centre["x"] - size["x"] / 2, centre["y"] - size["y"] / 2)
        hi = (centre["x"] + size["x"] / 2, centre["y"] + size["y"] / 2)
        require(TABLE_X[0] - EPS <= lo[0] and hi[0] <= TABLE_X[1] + EPS and
                TABLE_Y[0] - EPS <= lo[1] and hi[1] <= TABLE_Y[1] + EPS,
                f"{name}: {obstacle['id']} is not over the table")
        for entity in list(objects) + list(slots):
            x, y = footprint_xy(entity)
            dx = max(lo[0] - (x + half), (x - half) - hi[0])
            dy = max(lo[1] - (y + half), (y - half) - hi[1])
            require(max(dx, dy) >= CLUTTER_MIN_GAP - EPS,
                    f"{name}: {obstacle['id']} is {max(dx, dy):.4f} m from "
                    f"{entity.get('id', entity.get('label'))}, less than {CLUTTER_MIN_GAP}")


def scene(name, layout, objects=(), slots=()):
    """Assembles a Scene in proto field order; empty repeated fields are left out, as the mapping does."""
    result = {"name": name, "robotBase": layout["robotBase"], "obstacles": layout["obstacles"]}
    if objects:
        result["objects"] = list(objects)
    if slots:
        result["slots"] = list(slots)
    result["robot"] = layout["robot"]
    result["human"] = layout["human"]
    result["separationMonitoring"] = layout["separationMonitoring"]
    return result


def column_letter(column):
    require(0 <= column < 26, f"column index {column} has no single letter")
    return chr(ord("A") + column)


def mosaic_slots(mosaic_name, mosaic):
    """Slots of a mosaic, column-major (A1, A2, ...), checked against the labels of mosaics.json."""
    columns, rows, colours = mosaic["columns"], mosaic["rows"], mosaic["slots"]
    x0 = MOSAIC_CENTRE[0] - SLOT_PITCH * (columns - 1) / 2
    y0 = MOSAIC_CENTRE[1] - SLOT_PITCH * (rows - 1) / 2
    slots = []
    for column in range(columns):
        for row in range(rows):
            label = f"{column_letter(column)}{row + 1}"
            require(label in colours, f"{mosaic_name}: grid slot {label} missing from mosaics.json")
            position = (x0 + SLOT_PITCH * column, y0 + SLOT_PITCH * row, CUBE_CENTRE_Z)
            slots.append({"label": label, "pose": pose(position),
                          "requiredTags": {"color": colours[label]}})
    grid_labels = {slot["label"] for slot in slots}
    require(grid_labels == set(colours),
            f"{mosaic_name}: labels {sorted(set(colours) - grid_labels)} lie outside the "
            f"{columns}x{rows} grid")
    return slots


def row_positions(count, rows_y, colour):
    """Positions of `count` cubes in rows of at most ROW_CAPACITY, each row centred on x = 0."""
    require(count <= ROW_CAPACITY * len(rows_y),
            f"{count} {colour} cubes do not fit in {len(rows_y)} rows of {ROW_CAPACITY}")
    positions = []
    for row_y in rows_y:
        in_row = min(ROW_CAPACITY, count - len(positions))
        x0 = -ROW_PITCH_X * (in_row - 1) / 2
        positions += [(x0 + ROW_PITCH_X * i, row_y) for i in range(in_row)]
    return positions


def shared_block_positions(count):
    """Positions in two blocks left and right of the mosaic, filled alternately, each from its inner
    column outwards, a column at a time."""
    positions = []
    for index in range(count):
        side = -1.0 if index % 2 == 0 else 1.0
        in_side = index // 2
        column, row = divmod(in_side, len(SHARED_BLOCK_Y))
        x = side * (SHARED_BLOCK_INNER_X + SHARED_BLOCK_PITCH_X * column)
        positions.append((x, SHARED_BLOCK_Y[row]))
    return positions


def zone_for(colour, workers):
    """The supply zone of a colour, from the workers allowed to handle it."""
    zones = {
        ("robot",): lambda n: row_positions(n, ROBOT_ROWS_Y, colour),
        ("human",): lambda n: row_positions(n, HUMAN_ROWS_Y, colour),
        ("human", "robot"): shared_block_positions,
    }
    key = tuple(sorted(workers))
    require(key in zones, f"colour {colour}: no supply zone for allocation {list(workers)}")
    return key, zones[key]


def free_cube(colour, number, xy):
    """The free cube `number` of `colour`, resting on the table at xy."""
    return {
        "id": f"cube-{colour}-{number:02d}",
        "kind": "OBJECT_KIND_CUBE",
        "tags": {"color": colour},
        "pose": pose((xy[0], xy[1], CUBE_CENTRE_Z)),
        "size": vector3(CUBE_SIDE, CUBE_SIDE, CUBE_SIDE),
        "state": "OBJECT_STATE_FREE",
    }


def supply_objects(counts, allocation):
    """Free cubes, `counts[colour]` of each colour, placed in their colour's zone; sorted by id."""
    used_zones = {}
    objects = []
    for colour in sorted(counts):
        require(colour in allocation, f"colour {colour} has no allocation in mosaics.json")
        zone, place = zone_for(colour, allocation[colour])
        require(zone not in used_zones,
                f"colours {used_zones.get(zone)} and {colour} would share the supply zone {zone}")
        used_zones[zone] = colour
        for number, xy in enumerate(place(counts[colour]), start=1):
            objects.append(free_cube(colour, number, xy))
    return sorted(objects, key=lambda o: o["id"])


def footprint_xy(entity):
    position = entity["pose"]["position"]
    return position["x"], position["y"]


def gap(a, b):
    """Clearance between two CUBE_SIDE squares centred at a and b (negative when they overlap)."""
    return max(abs(a[0] - b[0]), abs(a[1] - b[1])) - CUBE_SIDE


def check_on_table(name, what, xy, tables):
    """The footprint at xy lies fully on one of `tables`, (id, x range, y range)."""
    half = CUBE_SIDE / 2
    for _, table_x, table_y in tables:
        if (table_x[0] - EPS <= xy[0] - half and xy[0] + half <= table_x[1] + EPS and
                table_y[0] - EPS <= xy[1] - half and xy[1] + half <= table_y[1] + EPS):
            return
    require(False, f"{name}: {what} at {xy} is not fully on a table: {tables}")


def check_clearances(name, objects, slots, tables=(("table", TABLE_X, TABLE_Y),)):
    """No two cubes, and no cube and slot, closer than MIN_GAP; no two slots overlapping; all on a table."""
    cubes = [(o["id"], footprint_xy(o)) for o in objects]
    targets = [(s["label"], footprint_xy(s)) for s in slots]
    for what, xy in cubes + targets:
        check_on_table(name, what, xy, tables)
    for i, (a_id, a) in enumerate(cubes):
        for b_id, b in cubes[i + 1:] + targets:
            require(gap(a, b) >= MIN_GAP - EPS,
                    f"{name}: {a_id} at {a} and {b_id} at {b} are {gap(a, b):.4f} m apart, "
                    f"less than {MIN_GAP}")
    for i, (a_label, a) in enumerate(targets):
        for b_label, b in targets[i + 1:]:
            require(gap(a, b) >= -EPS, f"{name}: slots {a_label} at {a} and {b_label} at {b} overlap")


def check_cubes(name, objects):
    for o in objects:
        z = o["pose"]["position"]["z"]
        require(abs(z - o["size"]["z"] / 2 - TABLE_TOP_Z) <= EPS,
                f"{name}: {o['id']} at z {z} does not rest on the table top at z {TABLE_TOP_Z}")


def check_allocation_sides(name, objects, allocation):
    """Robot-only cubes lie nearer the robot (smaller y) than every shared cube, human-only farther."""
    ys = {}
    for o in objects:
        ys.setdefault(o["tags"]["color"], []).append(o["pose"]["position"]["y"])
    by_zone = {tuple(sorted(allocation[c])): y for c, y in ys.items()}
    robot, shared, human = (by_zone.get(k, []) for k in (("robot",), ("human", "robot"), ("human",)))
    if robot and shared:
        require(max(robot) < min(shared), f"{name}: robot-only cubes reach y {max(robot)}, "
                                          f"past the shared cubes from y {min(shared)}")
    if human and shared:
        require(min(human) > max(shared), f"{name}: human-only cubes reach y {min(human)}, "
                                          f"before the shared cubes up to y {max(shared)}")


def check_supply_covers(name, objects, slots):
    have, need = {}, {}
    for o in objects:
        have[o["tags"]["color"]] = have.get(o["tags"]["color"], 0) + 1
    for s in slots:
        need[s["requiredTags"]["color"]] = need.get(s["requiredTags"]["color"], 0) + 1
    for colour, n in sorted(need.items()):
        require(have.get(colour, 0) >= n,
                f"{name}: {n} slots need {colour} but the supply has {have.get(colour, 0)}")


def mosaic_scene(name, layout, mosaic_name, mosaic, counts, allocation):
    slots = mosaic_slots(mosaic_name, mosaic)
    objects = supply_objects(counts, allocation)
    check_cubes(name, objects)
    check_clearances(name, objects, slots)
    check_allocation_sides(name, objects, allocation)
    check_supply_covers(name, objects, slots)
    return scene(name, layout, objects, slots)


def check_counts(mosaic_name, mosaic):
    """The per-colour counts of mosaics.json agree with its slot colours."""
    tallied = {}
    for colour in mosaic["slots"].values():
        tallied[colour] = tallied.get(colour, 0) + 1
    require(tallied == mosaic["counts"],
            f"{mosaic_name}: counts {mosaic['counts']} disagree with its slots {tallied}")
    require(len(mosaic["slots"]) == mosaic["columns"] * mosaic["rows"],
            f"{mosaic_name}: {len(mosaic['slots'])} slots for a {mosaic['columns']}x{mosaic['rows']} grid")


def build_scenes(reference):
    """All output files as {relative path: Scene dict}."""
    mosaics, allocation = reference["mosaics"], reference["allocation"]
    for mosaic_name, mosaic in mosaics.items():
        check_counts(mosaic_name, mosaic)
    require(FULL_MOSAIC in mosaics, f"{FULL_MOSAIC} missing from mosaics.json")
    all_counts = mosaics[FULL_MOSAIC]["counts"]

    layout = cell_layout()
    files = {pathlib.PurePosixPath("cell/cell.json"): scene("cell", layout)}
    for mosaic_name in sorted(mosaics, key=lambda m: len(mosaics[m]["slots"])):
        mosaic = mosaics[mosaic_name]
        files[pathlib.PurePosixPath(f"scenes/{mosaic_name}.json")] = mosaic_scene(
            mosaic_name, layout, mosaic_name, mosaic, mosaic["counts"], allocation)
    cluttered = cluttered_layout()
    name = f"{FULL_MOSAIC}-cluttered"
    files[pathlib.PurePosixPath(f"scenes/{name}.json")] = mosaic_scene(
        name, cluttered, FULL_MOSAIC, mosaics[FULL_MOSAIC], all_counts, allocation)
    check_clutter(name, cluttered, files[pathlib.PurePosixPath(f"scenes/{name}.json")]["objects"],
                  files[pathlib.PurePosixPath(f"scenes/{name}.json")]["slots"])
    files[pathlib.PurePosixPath("cell/two-sided.json")] = scene("two-sided", two_sided_layout())
    name = f"{FULL_MOSAIC}-two-sided"
    files[pathlib.PurePosixPath(f"scenes/{name}.json")] = two_sided_scene(
        name, FULL_MOSAIC, mosaics[FULL_MOSAIC], all_counts, allocation)
    for mosaic_name in ALL_CUBES_VARIANTS:
        require(mosaic_name in mosaics, f"{mosaic_name} missing from mosaics.json")
        name = f"{mosaic_name}-all-cubes"
        files[pathlib.PurePosixPath(f"scenes/{name}.json")] = mosaic_scene(
            name, layout, mosaic_name, mosaics[mosaic_name], all_counts, allocation)
    return files


def render(scene_dict):
    return json.dumps(scene_dict, indent=2, ensure_ascii=True, allow_nan=False) + "\n"


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mosaics", type=pathlib.Path, default=DEFAULT_MOSAICS,
                        help=f"mosaic reference (default: {DEFAULT_MOSAICS})")
    parser.add_argument("--out", type=pathlib.Path, default=DEFAULT_OUT,
                        help=f"output directory; files go to OUT/cell and OUT/scenes (default: {DEFAULT_OUT})")
    args = parser.parse_args(argv)

    with open(args.mosaics, encoding="utf-8") as f:
        reference = json.load(f)
    try:
        files = build_scenes(reference)
    except LayoutError as error:
        print(f"generate_scenes: {error}", file=sys.stderr)
        return 1
    for relative, scene_dict in files.items():
        path = args.out / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(render(scene_dict), encoding="utf-8", newline="\n")
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
