#pragma once
// What the service does with a scene or a process model that a caller sent as JSON, as the fuzzers drive
// it: read (proto/convert/json_files), validate, and when accepted use it (a collision world checked at
// the robot's stored configuration and with the human's mannequin; a search under a node cap). The
// outcome says whether it was accepted, the refusal if not, and which promised property failed if any.

#include <string>

#include "absl/status/status.h"
#include "core/collision/allowed_collision_sampling.h"
#include "core/robot/robot_model.h"

namespace tandem::testing {

struct JsonOutcome {
  bool accepted = false;
  absl::Status refusal;   // why it was refused (OK when accepted)
  std::string violation;  // a broken promise (a crash-free run can still break one); empty when none
};

// A refusal the caller can act on: INVALID_ARGUMENT or FAILED_PRECONDITION, with a message of at most
// 2000 bytes. Empty when it is one, else what is wrong with it.
std::string UnclearRefusal(const absl::Status& status);

JsonOutcome ConsumeSceneJson(const std::string& json, const robot::RobotModel& robot,
                             const collision::AllowedCollisionMatrix& acm);
JsonOutcome ConsumeProcessModelJson(const std::string& json);

}  // namespace tandem::testing
