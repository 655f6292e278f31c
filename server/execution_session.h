#pragma once
// What ExecutionService's source files share: the state it keeps per execution (its Session) and a few
// helpers. execution_service.cc starts, resumes and cancels executions, follows the scene and ticks;
// execution_streams.cc serves the workers' and watchers' streams; execution_records.cc makes snapshots
// and reads and writes the store. Private to them.

#include <algorithm>
#include <set>
#include <utility>
#include <cctype>
#include <cmath>

#include "core/action/offline_paths.h"
#include "core/action/tool_path.h"
#include "core/common/quote.h"
#include "core/common/str_cat.h"
#include "core/execution/object_offers.h"
#include "core/execution/planned_pick.h"
#include "core/execution/resumption.h"
#include "core/execution/used_object.h"
#include "core/model/eigen_pose.h"
#include "core/process/mosaic_model.h"
#include "core/process/movement_level.h"
#include "core/robot/joint_vector.h"
#include "proto/convert/execution/execution_convert.h"
#include "proto/convert/process_convert.h"
#include "proto/convert/scene_convert.h"
#include "server/call_termination.h"
#include "server/grpc_status.h"
#include "server/latest_update.h"

#include "server/execution_service.h"

namespace tandem::server {

using convert::FromProto;
using convert::ToProto;

using SteadyTime = std::chrono::steady_clock::time_point;

constexpr std::string_view kIdPrefix = "exec-";
constexpr int kDefaultPageSize = 50;
constexpr double kRealClockSkew_s = 0.5;
constexpr int kMaxPageSize = 500;
// How often the scene follower looks at the server's shutdown while no change comes.
constexpr auto kWriterPoll = std::chrono::milliseconds(100);

constexpr const char* kInterrupted = "interrupted";
// Dispatched or running: its worker has it.
inline bool InFlight(const execution::TaskProgress& task) {
  return task.status == execution::TaskStatus::kDispatched || task.status == execution::TaskStatus::kRunning;
}

// One of a capped number of open streams, held for the stream's life.
class StreamPlace {
 public:
  // A place when fewer than `cap` are taken; nullopt otherwise.
  static std::optional<StreamPlace> Take(std::atomic<int>& open, int cap) {
    if (open.fetch_add(1) >= cap) {
      open.fetch_sub(1);
      return std::nullopt;
    }
    return StreamPlace(open);
  }
  StreamPlace(StreamPlace&& other) noexcept : open_(std::exchange(other.open_, nullptr)) {}
  StreamPlace(const StreamPlace&) = delete;
  StreamPlace& operator=(const StreamPlace&) = delete;
  StreamPlace& operator=(StreamPlace&&) = delete;
  ~StreamPlace() {
    if (open_ != nullptr) open_->fetch_sub(1);
  }

 private:
  explicit StreamPlace(std::atomic<int>& open) : open_(&open) {}
  std::atomic<int>* open_;
};

// What a slow watcher is told of the updates it skipped, at most.
constexpr std::size_t kMaxSkippedDescription = 4096;
// Taken reports remembered per worker, to answer one sent again rather than take it twice.
constexpr std::size_t kRememberedReports = 256;

// A state as the store keeps it: lower case.
inline std::string StoredState(execution::ExecutionState state) {
  std::string name(execution::ToString(state));
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
  return name;
}

inline v1::ExecutionEventKind EventKindFromStored(const std::string& name) {
  for (int k = 0; k <= static_cast<int>(execution::ExecutionEventKind::kResumed); ++k) {
    const auto kind = static_cast<execution::ExecutionEventKind>(k);
    if (execution::ToString(kind) == name) return ToProto(kind);
  }
  return v1::EXECUTION_EVENT_KIND_UNSPECIFIED;
}

struct ExecutionService::Session {
  struct Worker {
    bool connected = false;
    // Counts the streams this worker has connected on; only the latest one writes or disconnects it.
    std::uint64_t stream = 0;
    // The latest stream's: called (with the session's mutex held) when its outbox has something to write,
    // when a newer stream replaces it, when the session ends or closes. Empty while disconnected.
    std::function<void()> wake;
    std::deque<v1::ConnectWorkerResponse> outbox;  // dispatches not yet written, kept while disconnected
    std::string bound_to;  // the credentials (tokens file entry) that first connected it
    std::optional<SteadyTime> disconnected_at;     // mid-execution drop, until it reconnects or times out
    // The reports taken, by sequence: their content, so that one sent again (after a reconnect, or after
    // an UNAVAILABLE) is answered, not taken twice, while a new report reusing a number (a restarted
    // worker) is taken.
    std::map<std::uint64_t, std::string> taken_reports;
  };
  // A watcher gets the latest snapshot, not every one: one that reads slowly skips to the newest.
  struct Watcher {
    LatestUpdate<v1::WatchExecutionResponse> updates{kMaxSkippedDescription};
    std::function<void()> wake;  // its stream's: an update to write, or the end
  };

  std::string id;
  v1::ClockMode clock_mode = v1::CLOCK_MODE_REAL;
  model::ProcessModel model;

  std::mutex mutex;
  std::unique_ptr<execution::Clock> clock;
  execution::VirtualClock* virtual_clock = nullptr;  // clock, when virtual
  std::unique_ptr<action::PathCache> path_cache;     // PRECOMPUTED only
  std::unique_ptr<execution::SceneActionPlanner> action_planner;
  std::unique_ptr<execution::Executive> executive;
  std::map<std::string, Worker> workers;
  std::vector<std::shared_ptr<Watcher>> watchers;
  std::map<std::string, action::ActionPlan> actions;  // robot tasks' dispatched actions
  std::map<std::string, std::vector<Eigen::Vector3d>> tool_paths;  // and where their tool goes (cell frame)
  std::map<std::string, std::vector<std::string>> offers;  // human tasks' offered cubes, as last dispatched
  // A movement-level execution's cubes: the one its plan chose for each task (the human is offered it).
  std::map<std::string, std::string> planned_cubes;
  // A resumed execution's history before its resume, as stored: its executive's events follow it.
  std::vector<v1::ExecutionEvent> earlier_history;
  // Robot tasks under way whose cube the scene records as GRASPED (by them): task id -> the cube.
  std::map<std::string, std::string> grasped;
  // Finished tasks' scene effects taken but not stored yet: stored with their events (Persist).
  std::vector<db::TaskDoneInScene> scene_effects;
  // Each task's last dispatch and its order, to send again to a worker that reconnects before starting it.
  std::map<std::string, std::pair<std::uint64_t, v1::ConnectWorkerResponse>> dispatched;
  std::uint64_t dispatch_count = 0;
  size_t published_history = 0;
  size_t stored_history = 0;
  bool snapshot_stored = false;
  bool stop_sent = false;
  // When the stop was queued (steady clock, ns; 0 while running): read without the session's lock, which
  // a running execution may hold while it plans a robot action.
  std::atomic<std::int64_t> ended_at_ns{0};
  bool closed = false;  // server shutdown

  bool Running() const { return executive->state() == execution::ExecutionState::kRunning; }
  // An outbox, a watcher's queue or the state changed: every stream is woken to look. Holds mutex.
  void Changed() {
    for (auto& entry : workers) {
      Worker& worker = entry.second;
      if (worker.wake) worker.wake();
    }
    for (const auto& watcher : watchers) {
      if (watcher->wake) watcher->wake();
    }
  }
};

}  // namespace tandem::server
