// A libFuzzer target (clang, -DTANDEM_FUZZ=ON; scripts/test runs it a bounded number of times) for the
// JSON the service reads: the first byte chooses a scene (even) or a process model (odd), the rest is the
// JSON, consumed as the service would (json_consumers.h). A broken promise aborts with its description;
// ASan and UBSan, built in, catch what crashes.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/collision/allowed_collision_sampling.h"
#include "core/robot/robot_model.h"
#include "proto/convert/json_files.h"
#include "tests/fuzz/json_consumers.h"

namespace {

std::string SourcePath(const std::string& relative) { return std::string(TANDEM_SOURCE_DIR_OF_FUZZER) + "/" + relative; }

template <typename T>
T OrDie(absl::StatusOr<T> value, const char* what) {
  if (!value.ok()) {
    std::fprintf(stderr, "json_fuzzer: %s: %s\n", what, value.status().ToString().c_str());
    std::abort();
  }
  return *std::move(value);
}

const tandem::robot::RobotModel& Robot() {
  static const auto* robot = new tandem::robot::RobotModel(
      OrDie(tandem::robot::RobotModel::FromUrdfFile(SourcePath("data/robot/ur5_track.urdf")), "the robot"));
  return *robot;
}

const tandem::collision::AllowedCollisionMatrix& Acm() {
  static const auto* acm = new tandem::collision::AllowedCollisionMatrix(OrDie(
      tandem::collision::ComputeAllowedCollisionMatrix(
          Robot(), OrDie(tandem::convert::ReadSceneFile(SourcePath("data/scenes/mosaic-9.json")), "mosaic-9"),
          {.num_samples = 500, .seed = 3}),
      "the allowed-collision matrix"));
  return *acm;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string json(reinterpret_cast<const char*>(data) + 1, size - 1);
  const tandem::testing::JsonOutcome outcome = (data[0] & 1) != 0
                                                   ? tandem::testing::ConsumeProcessModelJson(json)
                                                   : tandem::testing::ConsumeSceneJson(json, Robot(), Acm());
  if (!outcome.violation.empty()) {
    std::fprintf(stderr, "json_fuzzer: %s\n", outcome.violation.c_str());
    std::abort();
  }
  return 0;
}
