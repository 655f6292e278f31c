#include "core/process/model_families.h"

#include <algorithm>
#include <cmath>
#include <random>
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
  Draw draw(seed);
  GeneratedMosaic out;
  model::Scene& scene = out.scene;
  scene.name = StrCat("generated-", slots, "-seed", seed);
  scene.robot_base = base.robot_base;
  scene.robot = base.robot;
  scene.human = base.human;
  // The allocation: the paper's, or one where another colour is shared too.
  out.allocation = {{"orange", {WorkerKind::kRobot}},
                    {"white", {WorkerKind::kHuman}},
                    {"blue", {WorkerKind::kRobot, WorkerKind::kHuman}}};
  const int variant = draw.Below(3);
  if (variant == 1) out.allocation["white"] = {WorkerKind::kRobot, WorkerKind::kHuman};
  if (variant == 2) out.allocation["orange"] = {WorkerKind::kRobot, WorkerKind::kHuman};

  // The table and fixtures as in the base cell; mosaic, supply and posts in table coordinates, then moved
  // with the table.
  const double shift_x = draw.Uniform(-0.05, 0.05);
  const double shift_y = draw.Uniform(-0.05, 0.05);
  const double turn = draw.Uniform(-10.0, 10.0) * M_PI / 180.0;
  const model::Obstacle* table = nullptr;
  for (const model::Obstacle& obstacle : base.obstacles) {
    if (obstacle.id == "table") table = &obstacle;
    scene.obstacles.push_back(obstacle);
  }
  const double table_x = table ? table->pose.position.x : 0.0;
  const double table_y = table ? table->pose.position.y : 0.55;
  const double top_z = table ? table->pose.position.z + std::get<model::Box>(table->shape).size.z / 2 : 0.75;
  auto on_table = [&](double x, double y, double z) {
    // (x, y) relative to the table's centre, turned about it, then shifted.
    const double c = std::cos(turn);
    const double s = std::sin(turn);
    model::Pose pose;
    pose.position = {table_x + shift_x + c * x - s * y, table_y + shift_y + s * x + c * y, z};
    pose.orientation = {0.0, 0.0, std::sin(turn / 2), std::cos(turn / 2)};
    return pose;
  };
  for (model::Obstacle& obstacle : scene.obstacles) {
    if (obstacle.id != "table") continue;
    obstacle.pose = on_table(0.0, 0.0, obstacle.pose.position.z);
  }

  // Colours: a random mix, each colour at least one slot.
  const double orange_share = draw.Uniform(0.2, 0.45);
  const double white_share = draw.Uniform(0.2, 0.45);
  const int columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(slots))));
  const int rows = (slots + columns - 1) / columns;
  constexpr double kPitch = 0.06;
  constexpr double kCube = 0.05;
  const double cube_z = top_z + kCube / 2;
  std::map<std::string, int> cubes_of;
  for (int k = 0; k < slots; ++k) {
    const int row = k / columns;
    const int column = k % columns;
    const double u = draw.Uniform(0.0, 1.0);
    std::string colour = u < orange_share ? "orange" : u < orange_share + white_share ? "white" : "blue";
    if (k < 3) colour = k == 0 ? "orange" : k == 1 ? "white" : "blue";
    model::Slot slot;
    slot.label = StrCat(ColumnName(column), row + 1);
    // The mosaic centred on the table, rows towards the human.
    slot.pose = on_table((column - (columns - 1) / 2.0) * kPitch, (row - (rows - 1) / 2.0) * kPitch, cube_z);
    slot.required_tags = {{"color", colour}};
    scene.slots.push_back(std::move(slot));
    ++cubes_of[colour];
  }
  // Supply, clear of the mosaic: strips of two rows of 20 cubes at 7 cm along the robot's and the human's
  // edges of the table for the colours of one kind, two columns at each end of the table for shared
  // colours (past those 28, shared cubes go to the strips in turn).
  constexpr double kSupplyPitch = 0.07;
  int robot_side = 0;
  int human_side = 0;
  int ends = 0;
  auto strip = [&](int k, double side) {
    return std::pair<double, double>{-0.65 + kSupplyPitch * (k % 20), side * (0.365 - kSupplyPitch * (k / 20))};
  };
  for (const auto& [colour, count] : cubes_of) {
    const auto& kinds = out.allocation[colour];
    for (int n = 0; n < count; ++n) {
      std::pair<double, double> at;
      if (kinds.size() == 2 && ends < 28) {
        const int k = ends++;
        const double side = k % 2 == 0 ? -1.0 : 1.0;
        at = {side * (0.75 + kSupplyPitch * ((k / 2) % 2)), -0.2 + kSupplyPitch * (k / 4)};
      } else if (kinds.size() == 2) {
        at = (robot_side <= human_side) ? strip(robot_side++, -1.0) : strip(human_side++, 1.0);
      } else if (kinds.count(WorkerKind::kRobot)) {
        at = strip(robot_side++, -1.0);
      } else {
        at = strip(human_side++, 1.0);
      }
      const double x = at.first;
      const double y = at.second;
      model::Object cube;
      cube.id = StrCat("cube-", colour, "-", n + 1);
      cube.kind = model::ObjectKind::kCube;
      cube.tags = {{"color", colour}};
      cube.pose = on_table(x, y, cube_z);
      cube.size = {kCube, kCube, kCube};
      scene.objects.push_back(std::move(cube));
    }
  }
  // One or two posts on the table, in the free band between the mosaic and the supply at the ends.
  const int posts = 1 + draw.Below(2);
  for (int p = 0; p < posts; ++p) {
    model::Obstacle post;
    post.id = StrCat("post-", p + 1);
    post.shape = model::Box{{0.04, 0.04, 0.25}};
    const double side = p == 0 ? -1.0 : 1.0;
    const double half_width = (columns - 1) / 2.0 * kPitch + kCube;
    post.pose = on_table(side * (half_width + draw.Uniform(0.05, 0.1)), draw.Uniform(-0.1, 0.1), top_z + 0.125);
    scene.obstacles.push_back(std::move(post));
  }
  return out;
}

}  // namespace tandem::process
