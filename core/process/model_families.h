#pragma once
// Seeded families of process models and mosaic scenes beyond the four shipped ones, so that benchmarks
// and property tests measure the planner on cells it was not tuned to: multi-agent cells of any number
// of robots and humans, and mosaics with their own colour patterns, allocations, table poses and posts.
// Deterministic: the same options give the same model or scene, on every machine.

#include <cstdint>
#include <map>
#include <set>
#include <string>

#include "core/model/process_model.h"
#include "core/model/scene.h"

namespace tandem::process {

// A cell of `robots` robots and `humans` humans with `tasks` tasks laid out in rows of `columns`: each
// task comes after the one below it (row precedences, as cubes stacked in a wall), and is allocated by
// kind (about 30 % robot only, 20 % human only, the rest either kind). Every worker has its own speed;
// robots are faster than humans. Robot and human tasks in neighbouring cells slow each other (synergy).
struct CellFamilyOptions {
  int robots = 2;
  int humans = 2;
  int tasks = 100;
  int columns = 10;
  std::uint64_t seed = 1;
};
model::ProcessModel GenerateCellModel(const CellFamilyOptions& options);

// A mosaic of `slots` slots (a grid of about square shape) with a random colour pattern, one free cube of
// each slot's colour in the supply zone of the worker kinds its colour is allocated to, the table (with
// mosaic and supply) shifted by up to 5 cm and turned by up to 10 degrees, and one or two posts on the
// table clear of every slot and cube. `allocation` is the colour allocation the mosaic is meant for.
struct GeneratedMosaic {
  model::Scene scene;
  std::map<std::string, std::set<model::WorkerKind>> allocation;
};
// `base` gives the cell (robot base, track, human and robot configuration): e.g. a shipped mosaic scene.
GeneratedMosaic GenerateMosaic(const model::Scene& base, int slots, std::uint64_t seed);

}  // namespace tandem::process
