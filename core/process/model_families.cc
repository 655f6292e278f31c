#include "core/process/model_families.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "core/common/str_cat.h"

namespace tandem::process {
namespace {

using model::WorkerKind;

// Uniform reals from a seeded engine, the same on every standard library (std::uniform_real_distribution
// is not specified bit for bit).
class Draw {
 public:
  explicit Draw(std::uint64_t seed) : engine_(seed) {}
  double Uniform(double low, double high) {
    return low + (high - low) * static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0);
  }
  int Below(int n) { return static_cast<int>(Uniform(0.0, static_cast<double>(n))); }

 private:
  std::mt19937_64 engine_;
};

std::string ColumnName(int column) {
  std::string name;
  for (int c = column + 1; c > 0; c = (c - 1) / 26) name.insert(name.begin(), static_cast<char>('A' + (c - 1) % 26));
  return name;
}

// The allocation: the paper's, or one where another colour is shared too.
std::map<std::string, std::set<WorkerKind>> DrawAllocation(Draw& draw) {
  std::map<std::string, std::set<WorkerKind>> allocation = {{"orange", {WorkerKind::kRobot}},
                                                            {"white", {WorkerKind::kHuman}},
                                                            {"blue", {WorkerKind::kRobot, WorkerKind::kHuman}}};
  const int variant = draw.Below(3);
  if (variant == 1) allocation["white"] = {WorkerKind::kRobot, WorkerKind::kHuman};
  if (variant == 2) allocation["orange"] = {WorkerKind::kRobot, WorkerKind::kHuman};
  return allocation;
}

constexpr double kPitch = 0.06;  // between the mosaic's slots
constexpr double kCube = 0.05;

// The base cell's table, shifted and turned a little: the mosaic, the supply and the posts are laid out in
// table coordinates and moved with it.
class TableFrame {
 public:
  TableFrame(const model::Scene& base, Draw& draw)
      : shift_x_(draw.Uniform(-0.05, 0.05)),
        shift_y_(draw.Uniform(-0.05, 0.05)),
        turn_(draw.Uniform(-10.0, 10.0) * M_PI / 180.0) {
    const model::Obstacle* table = nullptr;
    for (const model::Obstacle& obstacle : base.obstacles) {
      if (obstacle.id == "table") table = &obstacle;
    }
    x_ = table ? table->pose.position.x : 0.0;
    y_ = table ? table->pose.position.y : 0.55;
    top_z_ = table ? table->pose.position.z + std::get<model::Box>(table->shape).size.z / 2 : 0.75;
  }

  // (x, y) relative to the table's centre, turned about it, then shifted; z as it is.
  model::Pose At(double x, double y, double z) const {
    const double c = std::cos(turn_);
    const double s = std::sin(turn_);
    model::Pose pose;
    pose.position = {x_ + shift_x_ + c * x - s * y, y_ + shift_y_ + s * x + c * y, z};
    pose.orientation = {0.0, 0.0, std::sin(turn_ / 2), std::cos(turn_ / 2)};
    return pose;
  }
  double top_z() const { return top_z_; }
  double cube_z() const { return top_z_ + kCube / 2; }

 private:
  double shift_x_;
  double shift_y_;
  double turn_;
  double x_ = 0.0;
  double y_ = 0.0;
  double top_z_ = 0.0;
};

// The mosaic's slots in rows and columns, as square as their number allows.
struct MosaicGrid {
  explicit MosaicGrid(int slot_count)
      : slots(slot_count),
        columns(static_cast<int>(std::ceil(std::sqrt(static_cast<double>(slot_count))))),
        rows((slot_count + columns - 1) / columns) {}
  int slots;
  int columns;
  int rows;
};

// The slots, centred on the table with rows towards the human, in a random mix of colours, each colour
// at least one slot. Returns how many slots each colour has.
std::map<std::string, int> LayMosaic(Draw& draw, const TableFrame& table, const MosaicGrid& grid, model::Scene& scene) {
  const double orange_share = draw.Uniform(0.2, 0.45);
  const double white_share = draw.Uniform(0.2, 0.45);
  std::map<std::string, int> cubes_of;
  for (int k = 0; k < grid.slots; ++k) {
    const int row = k / grid.columns;
    const int column = k % grid.columns;
    const double u = draw.Uniform(0.0, 1.0);
    std::string colour = u < orange_share ? "orange" : u < orange_share + white_share ? "white" : "blue";
    if (k < 3) colour = k == 0 ? "orange" : k == 1 ? "white" : "blue";
    model::Slot slot;
    slot.label = StrCat(ColumnName(column), row + 1);
    slot.pose =
        table.At((column - (grid.columns - 1) / 2.0) * kPitch, (row - (grid.rows - 1) / 2.0) * kPitch, table.cube_z());
    slot.required_tags = {{"color", colour}};
    scene.slots.push_back(std::move(slot));
    ++cubes_of[colour];
  }
  return cubes_of;
}

// Supply, clear of the mosaic: strips of two rows of 20 cubes at 7 cm along the robot's and the human's
// edges of the table for the colours of one kind, two columns at each end of the table for shared
// colours (past those 28, shared cubes go to the strips in turn).
void LaySupply(const std::map<std::string, int>& cubes_of,
               const std::map<std::string, std::set<WorkerKind>>& allocation, const TableFrame& table,
               model::Scene& scene) {
  constexpr double kSupplyPitch = 0.07;
  int robot_side = 0;
  int human_side = 0;
  int ends = 0;
  auto strip = [&](int k, double side) {
    const int row = k / 20;
    return std::pair<double, double>{-0.65 + kSupplyPitch * (k % 20), side * (0.365 - kSupplyPitch * row)};
  };
  for (const auto& [colour, count] : cubes_of) {
    const auto& kinds = allocation.at(colour);
    for (int n = 0; n < count; ++n) {
      std::pair<double, double> at;
      if (kinds.size() == 2 && ends < 28) {
        const int k = ends++;
        const double side = k % 2 == 0 ? -1.0 : 1.0;
        const int row = k / 4;
        at = {side * (0.75 + kSupplyPitch * ((k / 2) % 2)), -0.2 + kSupplyPitch * row};
      } else if (kinds.size() == 2) {
        at = (robot_side <= human_side) ? strip(robot_side++, -1.0) : strip(human_side++, 1.0);
      } else if (kinds.count(WorkerKind::kRobot)) {
        at = strip(robot_side++, -1.0);
      } else {
        at = strip(human_side++, 1.0);
      }
      model::Object cube;
      cube.id = StrCat("cube-", colour, "-", n + 1);
      cube.kind = model::ObjectKind::kCube;
      cube.tags = {{"color", colour}};
      cube.pose = table.At(at.first, at.second, table.cube_z());
      cube.size = {kCube, kCube, kCube};
      scene.objects.push_back(std::move(cube));
    }
  }
}

// One or two posts on the table, in the free band between the mosaic and the supply at the ends.
void PlacePosts(Draw& draw, const TableFrame& table, const MosaicGrid& grid, model::Scene& scene) {
  const int posts = 1 + draw.Below(2);
  for (int p = 0; p < posts; ++p) {
    model::Obstacle post;
    post.id = StrCat("post-", p + 1);
    post.shape = model::Box{{0.04, 0.04, 0.25}};
    const double side = p == 0 ? -1.0 : 1.0;
    const double half_width = (grid.columns - 1) / 2.0 * kPitch + kCube;
    // Drawn one at a time: the order of a call's arguments is the compiler's.
    const double y = draw.Uniform(-0.1, 0.1);
    const double out_of_mosaic = draw.Uniform(0.05, 0.1);
    post.pose = table.At(side * (half_width + out_of_mosaic), y, table.top_z() + 0.125);
    scene.obstacles.push_back(std::move(post));
  }
}

}  // namespace

model::ProcessModel GenerateCellModel(const CellFamilyOptions& options) {
  Draw draw(options.seed);
  model::ProcessModel m;
  m.name = StrCat("cell-", options.robots, "x", options.humans, "-", options.tasks, "-seed", options.seed);
  std::vector<double> speed;
  for (int r = 0; r < options.robots; ++r) {
    m.workers.push_back({StrCat("robot", r + 1), WorkerKind::kRobot, model::Controllability::kUnspecified});
    speed.push_back(draw.Uniform(0.8, 1.0));
  }
  for (int h = 0; h < options.humans; ++h) {
    m.workers.push_back({StrCat("human", h + 1), WorkerKind::kHuman, model::Controllability::kUnspecified});
    speed.push_back(draw.Uniform(1.2, 1.5));
  }
  const int columns = std::max(1, options.columns);
  struct Cell {
    bool robot = false;
    bool human = false;
    double base = 0.0;
  };
  std::vector<Cell> cells(static_cast<size_t>(options.tasks));
  for (int t = 0; t < options.tasks; ++t) {
    const int row = t / columns;
    const int column = t % columns;
    const std::string id = StrCat("PickPlace_", ColumnName(column), row + 1);
    const double kind = draw.Uniform(0.0, 1.0);
    Cell& cell = cells[t];
    cell.robot = kind < 0.3 || kind >= 0.5;
    cell.human = kind >= 0.3;
    cell.base = draw.Uniform(3.0, 6.0);
    model::Task task{id, {}};
    for (size_t w = 0; w < m.workers.size(); ++w) {
      const bool robot = m.workers[w].kind == WorkerKind::kRobot;
      if (robot ? !cell.robot : !cell.human) continue;
      const double nominal = cell.base * speed[w];
      task.durations.push_back({m.workers[w].id, nominal, nominal * (robot ? 0.10 : 0.25)});
    }
    m.tasks.push_back(std::move(task));
    if (column == 0) m.targets.push_back({StrCat("DoRow_", row + 1), {}});
    m.targets.back().task_ids.push_back(id);
    if (row > 0) m.precedences.push_back({m.tasks[t - columns].id, id, 0.0});
  }
  // Synergy between a robot task and a human task in neighbouring cells (same row or the rows next to it).
  for (int t = 0; t < options.tasks; ++t) {
    if (!cells[t].robot) continue;
    for (int u = 0; u < options.tasks; ++u) {
      if (u == t || !cells[u].human) continue;
      const int rows_apart = std::abs(t / columns - u / columns);
      const int columns_apart = std::abs(t % columns - u % columns);
      if (rows_apart + columns_apart != 1) continue;
      m.synergy.push_back({m.tasks[t].id, m.tasks[u].id, 0.3 * cells[t].base});
    }
  }
  return m;
}

GeneratedMosaic GenerateMosaic(const model::Scene& base, int slots, std::uint64_t seed) {
  // One engine for the whole mosaic, drawn from in this order: the same seed, the same mosaic.
  Draw draw(seed);
  GeneratedMosaic out;
  model::Scene& scene = out.scene;
  scene.name = StrCat("generated-", slots, "-seed", seed);
  scene.robot_base = base.robot_base;
  scene.robot = base.robot;
  scene.human = base.human;
  out.allocation = DrawAllocation(draw);
  const TableFrame table(base, draw);
  for (model::Obstacle obstacle : base.obstacles) {
    if (obstacle.id == "table") obstacle.pose = table.At(0.0, 0.0, obstacle.pose.position.z);
    scene.obstacles.push_back(std::move(obstacle));
  }
  const MosaicGrid grid(slots);
  const std::map<std::string, int> cubes_of = LayMosaic(draw, table, grid, scene);
  LaySupply(cubes_of, out.allocation, table, scene);
  PlacePosts(draw, table, grid, scene);
  return out;
}

}  // namespace tandem::process
