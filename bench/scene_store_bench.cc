// scene_store: how fast the SQLite scene store serves the 50-cube mosaic — a whole import (one
// transaction with synchronous=FULL), a full read, a tag-filtered listing and a single-object update.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "db/scene_store.h"
#include "proto/convert/json_files.h"

namespace {

tandem::model::Scene LoadMosaic50() {
  auto scene = tandem::convert::ReadSceneFile(std::string(TANDEM_DATA_DIR) + "/scenes/mosaic-50.json");
  if (!scene.ok()) std::abort();
  return *std::move(scene);
}

// A store in a fresh file holding the 50-cube mosaic.
struct Fixture {
  Fixture() : path(std::filesystem::temp_directory_path() / ("tandem-bench-" + std::to_string(getpid()) + ".db")) {
    std::filesystem::remove(path);
    store = *tandem::db::SceneStore::Open(path.string());
    if (!store->ImportScene(scene).ok()) std::abort();
  }
  ~Fixture() {
    store.reset();
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + suffix);
  }
  tandem::model::Scene scene = LoadMosaic50();
  std::filesystem::path path;
  std::unique_ptr<tandem::db::SceneStore> store;
};

void BM_ImportMosaic50(benchmark::State& state) {
  Fixture fixture;
  for (auto _ : state) benchmark::DoNotOptimize(fixture.store->ImportScene(fixture.scene));
}
BENCHMARK(BM_ImportMosaic50)->Unit(benchmark::kMillisecond);

void BM_GetScene(benchmark::State& state) {
  Fixture fixture;
  for (auto _ : state) benchmark::DoNotOptimize(fixture.store->GetScene());
}
BENCHMARK(BM_GetScene)->Unit(benchmark::kMicrosecond);

void BM_ListBlueObjects(benchmark::State& state) {
  Fixture fixture;
  tandem::db::ObjectQuery query;
  query.tags = {{"color", "blue"}};
  for (auto _ : state) benchmark::DoNotOptimize(fixture.store->ListObjects(query));
}
BENCHMARK(BM_ListBlueObjects)->Unit(benchmark::kMicrosecond);

void BM_UpdateObjectPose(benchmark::State& state) {
  Fixture fixture;
  double x = 0;
  for (auto _ : state) {
    x += 1e-6;
    benchmark::DoNotOptimize(fixture.store->UpdateObject("cube-blue-01", [x](tandem::model::Object& object) {
      object.pose.position.x = x;
      return absl::OkStatus();
    }));
  }
}
BENCHMARK(BM_UpdateObjectPose)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
