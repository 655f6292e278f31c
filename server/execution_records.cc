#include "server/execution_service.h"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include "server/execution_session.h"

namespace tandem::server {

v1::Execution ExecutionService::Snapshot(const Session& session, bool details) const {
  const execution::Executive& executive = *session.executive;
  v1::Execution out;
  out.set_id(session.id);
  out.set_state(ToProto(executive.state()));
  *out.mutable_plan() = ToProto(executive.plan());
  *out.mutable_initial_plan() = ToProto(executive.initial_plan());
  *out.mutable_metrics() = ToProto(executive.Metrics());
  out.set_failure(executive.failure());
  out.set_plan_origin_s(executive.plan_origin_s());
  out.set_clock(session.clock_mode);
  out.set_now_s(session.clock->NowS());
  if (details) {
    for (const auto& task : executive.Progress()) {
      v1::TaskProgress& progress = *out.add_tasks() = ToProto(task);
      const auto path = session.tool_paths.find(task.task_id);
      if (path == session.tool_paths.end() || !InFlight(task)) continue;
      for (const Eigen::Vector3d& point : path->second) {
        v1::Vector3& at = *progress.add_tool_path();
        at.set_x(point.x());
        at.set_y(point.y());
        at.set_z(point.z());
      }
    }
    for (const v1::ExecutionEvent& event : session.earlier_history) *out.add_history() = event;
    for (const auto& event : executive.history()) *out.add_history() = ToProto(event);
  }
  return out;
}

absl::Status ExecutionService::Persist(Session& session) {
  const auto& history = session.executive->history();
  // Every change of state is an event of the history: without a new one (a heartbeat, a real-time tick)
  // there is nothing new to store, and no reason for a synchronous write.
  if (session.snapshot_stored && history.size() == session.stored_history) return absl::OkStatus();
  db::StoredExecution stored{session.id, StoredState(session.executive->state()), {}, {}};
  v1::Execution snapshot = Snapshot(session, /*details=*/true);
  snapshot.clear_history();  // stored as rows
  // A tool path is for live viewers, derived from the action in flight: not written with every report.
  for (v1::TaskProgress& task : *snapshot.mutable_tasks()) task.clear_tool_path();
  google::protobuf::util::JsonPrintOptions print;
  if (auto printed = google::protobuf::util::MessageToJsonString(snapshot, &stored.snapshot, print); !printed.ok()) {
    return absl::InternalError(StrCat("execution ", session.id, ": its state cannot be written as JSON: ", printed.message()));
  }
  std::vector<db::StoredExecutionEvent> events;
  for (size_t i = session.stored_history; i < history.size(); ++i) {
    const execution::ExecutionEvent& e = history[i];
    events.push_back({e.time_s, std::string(execution::ToString(e.kind)), e.task_id, e.worker_id, e.detail});
  }
  const auto first = static_cast<std::int64_t>(session.earlier_history.size() + session.stored_history);
  absl::Status written = absl::UnknownError("not written");
  if (!session.scene_effects.empty()) {
    // The finished tasks' scene effects commit with their events, or neither does.
    written = scene_.RecordTasksDone(session.scene_effects, [&](SQLite::Database& database) {
      return db::ExecutionStore::WriteUpdate(database, stored, first, events);
    });
    if (written.ok() || written.code() != absl::StatusCode::kUnavailable) session.scene_effects.clear();
    if (!written.ok() && written.code() != absl::StatusCode::kUnavailable) {
      // The scene changed under a finished task since it was checked (an operator took the cube or the
      // slot): the scene's change stands, the progress is stored without the effect, and the slot left
      // empty reopens its task at the next look (ReopenEmptiedSlots).
      spdlog::error("execution {}: the scene cannot record what its tasks did: {}", session.id, written.ToString());
      written = executions_.Update(stored, first, events);
    }
  } else {
    written = executions_.Update(stored, first, events);
  }
  if (!written.ok()) {
    spdlog::error("execution {}: {}", session.id, written.ToString());
    return absl::UnavailableError(StrCat("execution ", session.id, ": its progress cannot be stored (",
                                         written.message(), "); the report was taken: send it again"));
  }
  session.stored_history = history.size();
  session.snapshot_stored = true;
  return absl::OkStatus();
}

absl::StatusOr<v1::Execution> ExecutionService::Stored(const std::string& id, bool details) {
  auto stored = executions_.Get(id);
  if (!stored.ok()) return stored.status();
  return FromStored(*stored, details);
}

absl::StatusOr<v1::Execution> ExecutionService::FromStored(const db::StoredExecution& stored, bool details) {
  const std::string& id = stored.id;
  v1::Execution execution;
  google::protobuf::util::JsonParseOptions parse;
  if (!google::protobuf::util::JsonStringToMessage(stored.snapshot, &execution, parse).ok()) {
    return absl::DataLossError(StrCat("execution ", id, ": its stored snapshot cannot be read"));
  }
  if (stored.state == kInterrupted) {
    execution.set_state(v1::EXECUTION_STATE_INTERRUPTED);
    execution.set_failure("the server stopped while it ran; its history ends at the last report it took");
  }
  if (!details) {
    execution.clear_tasks();
    return execution;
  }
  auto events = executions_.Events(id);
  if (!events.ok()) return events.status();
  for (const db::StoredExecutionEvent& e : *events) {
    v1::ExecutionEvent* event = execution.add_history();
    event->set_time_s(e.time_s);
    event->set_kind(EventKindFromStored(e.kind));
    event->set_task_id(e.task_id);
    event->set_worker_id(e.worker_id);
    event->set_detail(e.detail);
  }
  return execution;
}

grpc::Status ExecutionService::GetExecution(grpc::ServerContext* context, const v1::GetExecutionRequest* request,
                                            v1::GetExecutionResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.ExecutionService/GetExecution"); !denied.ok()) return denied;
  const std::shared_ptr<Session> session = Find(request->execution_id());
  if (!session) {
    auto stored = Stored(request->execution_id(), /*details=*/true);
    if (!stored.ok()) return ToGrpcStatus(stored.status());
    *response->mutable_execution() = *std::move(stored);
    return grpc::Status::OK;
  }
  std::lock_guard lock(session->mutex);
  *response->mutable_execution() = Snapshot(*session, /*details=*/true);
  return grpc::Status::OK;
}

grpc::Status ExecutionService::ListExecutions(grpc::ServerContext* context, const v1::ListExecutionsRequest* request,
                                              v1::ListExecutionsResponse* response) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.ExecutionService/ListExecutions"); !denied.ok()) return denied;
  if (request->page_size() < 0 || request->page_size() > kMaxPageSize) {
    return {grpc::StatusCode::INVALID_ARGUMENT, StrCat("page_size: ", request->page_size(), " must be in [0, ", kMaxPageSize, "]")};
  }
  const int page_size = request->page_size() == 0 ? kDefaultPageSize : request->page_size();
  size_t offset = 0;
  if (!request->page_token().empty()) {
    const std::string& token = request->page_token();
    const bool digits = token.size() <= 9 && std::all_of(token.begin(), token.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (!digits) return {grpc::StatusCode::INVALID_ARGUMENT, "page_token: not a token this service gave"};
    offset = std::stoul(token);
  }
  // The store holds every execution, this run's (stored at each change) and earlier runs'.
  auto stored = executions_.List();
  if (!stored.ok()) return ToGrpcStatus(stored.status());
  for (size_t i = offset; i < stored->size() && i < offset + static_cast<size_t>(page_size); ++i) {
    auto execution = FromStored((*stored)[i], /*details=*/false);
    if (!execution.ok()) return ToGrpcStatus(execution.status());
    *response->add_executions() = *std::move(execution);
  }
  if (offset + static_cast<size_t>(page_size) < stored->size()) {
    response->set_next_page_token(std::to_string(offset + static_cast<size_t>(page_size)));
  }
  return grpc::Status::OK;
}

}  // namespace tandem::server
