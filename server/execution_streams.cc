#include "server/execution_service.h"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include "server/execution_session.h"

namespace tandem::server {

grpc::Status ExecutionService::HandleReport(Session& session, const std::string& worker_id,
                                            const v1::ConnectWorkerRequest& request) {
  if (!request.execution_id().empty() && request.execution_id() != session.id) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            StrCat("execution_id: ", Quoted(request.execution_id()), ", but this stream is for ", session.id)};
  }
  if (!request.worker_id().empty() && request.worker_id() != worker_id) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            StrCat("worker_id: ", Quoted(request.worker_id()), ", but this stream is worker ", worker_id, "'s")};
  }
  if (!std::isfinite(request.time_s()) || request.time_s() > execution::kMaxExecutionTime_s) {
    return {grpc::StatusCode::INVALID_ARGUMENT, StrCat("time_s: ", request.time_s(), " is not a time of an execution (at most ",
                                                       execution::kMaxExecutionTime_s, " s)")};
  }
  WithdrawStaleActions(session);
  Session::Worker& worker = session.workers[worker_id];
  const bool heartbeat = request.event() == v1::TASK_EVENT_KIND_UNSPECIFIED;
  const std::string content = heartbeat || request.sequence() == 0 ? std::string() : request.SerializeAsString();
  if (!content.empty()) {
    if (auto taken = worker.taken_reports.find(request.sequence());
        taken != worker.taken_reports.end() && taken->second == content) {
      // Sent again: it was taken; answered once it is stored.
      return ToGrpcStatus(Persist(session));
    }
  }
  std::optional<execution::WorkerEvent> event;
  if (!heartbeat) {
    auto converted = FromProto(request);
    if (!converted.ok()) return ToGrpcStatus(converted.status());
    converted->worker_id = worker_id;
    event = *std::move(converted);
  }
  // A virtual clock moves to the latest time a worker reports, once the report is known to be taken; what
  // falls due on the way is done first.
  if (session.virtual_clock && request.time_s() > session.virtual_clock->NowS() && session.Running()) {
    if (event) {
      if (auto s = session.executive->Check(*event, request.time_s()); !s.ok()) return ToGrpcStatus(s);
    }
    if (auto s = session.virtual_clock->AdvanceTo(request.time_s()); !s.ok()) return ToGrpcStatus(s);
    if (auto s = StepAndPublish(session, {}); !s.ok() && !event) return ToGrpcStatus(s);
  }
  if (!event) return grpc::Status::OK;
  if (request.has_robot_configuration()) {
    if (auto s = RecordWhereTheRobotStands(session, worker_id, *event, request.robot_configuration()); !s.ok()) {
      return ToGrpcStatus(s);
    }
  }
  // A report is taken on the scene as stored: a finished task's effect that could not be written yet is
  // written first.
  if (!session.scene_effects.empty()) {
    if (auto s = Persist(session); !s.ok()) return ToGrpcStatus(s);
  }
  if (auto s = session.executive->Report(*event); !s.ok()) return ToGrpcStatus(s);
  if (!content.empty()) {
    worker.taken_reports[request.sequence()] = content;
    // A worker resends only its latest reports; the oldest are forgotten.
    while (worker.taken_reports.size() > kRememberedReports) worker.taken_reports.erase(worker.taken_reports.begin());
  }
  return ToGrpcStatus(StepAndPublish(session, {}));
}

absl::Status ExecutionService::RecordWhereTheRobotStands(Session& session, const std::string& worker_id,
                                                        const execution::WorkerEvent& event,
                                                        const v1::RobotConfiguration& stands) {
  const bool robot = std::any_of(session.model.workers.begin(), session.model.workers.end(), [&](const model::Worker& w) {
    return w.id == worker_id && w.kind == model::WorkerKind::kRobot;
  });
  const bool stopped = event.kind == execution::WorkerEventKind::kFailed || event.kind == execution::WorkerEventKind::kRefused;
  if (!robot || !stopped) {
    return absl::InvalidArgumentError("robot_configuration: only a robot's FAILED or REFUSED report carries one");
  }
  // Checked as the report would be: a report that will be refused records nothing.
  if (auto s = session.executive->Check(event, session.clock->NowS()); !s.ok()) return s;
  const model::RobotConfiguration configuration = FromProto(stands);
  if (auto valid = robot::JointVector(robot_, configuration, "robot_configuration"); !valid.ok()) return valid.status();
  return scene_.RecordRobotConfiguration(configuration);
}

void ExecutionService::Answer(Session& session, const std::string& worker_id, v1::ConnectWorkerResponse answer) {
  Session::Worker& worker = session.workers[worker_id];
  // Before a stop: the report that ended the execution is answered, then the stream is told to stop.
  const auto stop = std::find_if(worker.outbox.begin(), worker.outbox.end(),
                                 [](const v1::ConnectWorkerResponse& m) { return m.stop(); });
  worker.outbox.insert(stop, std::move(answer));
  session.changed.notify_all();
}

void ExecutionService::Resend(Session& session, const std::string& worker_id) {
  Session::Worker& worker = session.workers[worker_id];
  // What the old stream had queued or written may never have arrived: its dispatches are sent again, the
  // stop kept; its answers were for that stream (a report sent again is answered again).
  std::deque<v1::ConnectWorkerResponse> kept;
  for (v1::ConnectWorkerResponse& message : worker.outbox) {
    if (message.stop()) kept.push_back(std::move(message));
  }
  std::vector<const std::pair<std::uint64_t, v1::ConnectWorkerResponse>*> pending;
  for (const execution::TaskProgress& task : session.executive->Progress()) {
    if (task.worker_id != worker_id || task.status != execution::TaskStatus::kDispatched) continue;
    if (auto sent = session.dispatched.find(task.task_id); sent != session.dispatched.end()) pending.push_back(&sent->second);
  }
  std::sort(pending.begin(), pending.end(), [](const auto* a, const auto* b) { return a->first < b->first; });
  worker.outbox.clear();
  for (const auto* dispatch : pending) worker.outbox.push_back(dispatch->second);
  for (v1::ConnectWorkerResponse& message : kept) worker.outbox.push_back(std::move(message));
  session.changed.notify_all();
}

grpc::Status ExecutionService::ConnectWorker(
    grpc::ServerContext* context, grpc::ServerReaderWriter<v1::ConnectWorkerResponse, v1::ConnectWorkerRequest>* stream) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.ExecutionService/ConnectWorker"); !denied.ok()) return denied;
  const std::optional<StreamPlace> place = StreamPlace::Take(open_worker_streams_, options_.max_worker_streams);
  if (!place) {
    return {grpc::StatusCode::RESOURCE_EXHAUSTED,
            StrCat(options_.max_worker_streams, " ConnectWorker streams are open, the most this server takes")};
  }
  stream->SendInitialMetadata();  // the stream is taken: the worker may wait for this before it reports
  v1::ConnectWorkerRequest first;
  if (!stream->Read(&first)) return {grpc::StatusCode::INVALID_ARGUMENT, "the stream closed before its first message"};
  if (first.worker_id().empty()) {
    return {grpc::StatusCode::INVALID_ARGUMENT, "worker_id: the first message must name the worker"};
  }
  const std::shared_ptr<Session> session = Find(first.execution_id());
  if (!session) return {grpc::StatusCode::NOT_FOUND, StrCat("execution ", Quoted(first.execution_id()), " not found")};
  const std::string worker_id = first.worker_id();
  Session::Worker* worker = nullptr;
  std::uint64_t my_stream = 0;
  {
    std::lock_guard lock(session->mutex);
    const bool in_model = std::any_of(session->model.workers.begin(), session->model.workers.end(),
                                      [&](const model::Worker& w) { return w.id == worker_id; });
    if (!in_model) {
      return {grpc::StatusCode::INVALID_ARGUMENT,
              StrCat("worker_id: ", Quoted(worker_id), " is not a worker of execution ", session->id, "'s model")};
    }
    const Caller caller = access_.Identify(*context);
    if (grpc::Status denied = AccessControl::RequireWorker(caller, worker_id); !denied.ok()) return denied;
    worker = &session->workers[worker_id];
    // A worker id is bound to the credentials that first connected it: another caller's stream (an HMI's
    // token) cannot take over the robot, or report its tasks; an admin can.
    if (!worker->bound_to.empty() && worker->bound_to != caller.name && caller.role < Role::kAdmin) {
      return {grpc::StatusCode::PERMISSION_DENIED,
              StrCat("worker_id: ", Quoted(worker_id), " is bound to the credentials of ", Escaped(worker->bound_to, 64, false),
                     " for execution ", session->id)};
    }
    if (worker->bound_to.empty()) worker->bound_to = caller.name;
    if (worker->connected) {
      // The worker is back on a new stream: the old one is half-open (its peer gone without a FIN) or about
      // to close. It is ended, and this one takes over.
      spdlog::warn("execution {}: worker {} reconnected; its earlier stream is closed", session->id, worker_id);
      worker->context->TryCancel();
    }
    worker->connected = true;
    worker->context = context;
    my_stream = ++worker->stream;
    worker->disconnected_at.reset();
    Resend(*session, worker_id);
  }

  bool reading_done = false;  // guarded by session->mutex
  const auto replaced = [&] { return worker->stream != my_stream; };
  std::thread writer([&] {
    std::unique_lock lock(session->mutex);
    while (true) {
      session->changed.wait_for(lock, kWriterPoll, [&] {
        return !worker->outbox.empty() || reading_done || session->closed || replaced();
      });
      if (replaced()) break;
      if (!worker->outbox.empty()) {
        const v1::ConnectWorkerResponse message = std::move(worker->outbox.front());
        worker->outbox.pop_front();
        lock.unlock();
        const bool written = stream->Write(message);
        lock.lock();
        if (!written || message.stop()) break;
        continue;
      }
      if (reading_done || session->closed || context->IsCancelled()) break;
    }
  });
  // Handles a message and answers it after everything it caused is queued: an acknowledgement when it
  // asks for one, a rejection whenever it was not taken (the stream stays open). False once a newer
  // stream has replaced this one.
  const auto handle = [&](const v1::ConnectWorkerRequest& request) {
    // One lock from the report to its answer: the writer cannot send a stop the report caused before it.
    std::lock_guard lock(session->mutex);
    if (replaced()) return false;
    const grpc::Status handled = HandleReport(*session, worker_id, request);
    v1::ConnectWorkerResponse answer;
    if (!handled.ok()) {
      answer.mutable_rejected()->set_sequence(request.sequence());
      answer.mutable_rejected()->set_code(static_cast<int>(handled.error_code()));
      answer.mutable_rejected()->set_message(handled.error_message());
    } else if (request.sequence() > 0) {
      answer.set_acknowledged_sequence(request.sequence());
    } else {
      return true;
    }
    Answer(*session, worker_id, std::move(answer));
    return true;
  };
  handle(first);
  v1::ConnectWorkerRequest message;
  while (stream->Read(&message) && handle(message)) {
  }
  {
    std::lock_guard lock(session->mutex);
    reading_done = true;
    session->changed.notify_all();
  }
  writer.join();
  std::lock_guard lock(session->mutex);
  if (replaced()) {
    return {grpc::StatusCode::ABORTED, StrCat("worker ", worker_id, " connected to execution ", session->id,
                                              " on a newer stream, which replaces this one")};
  }
  worker->connected = false;
  worker->context = nullptr;
  if (session->Running()) worker->disconnected_at = std::chrono::steady_clock::now();
  return grpc::Status::OK;
}

grpc::Status ExecutionService::WatchExecution(grpc::ServerContext* context, const v1::WatchExecutionRequest* request,
                                              grpc::ServerWriter<v1::WatchExecutionResponse>* writer) {
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.ExecutionService/WatchExecution"); !denied.ok()) return denied;
  const std::shared_ptr<Session> session = Find(request->execution_id());
  if (!session) {
    // An execution of an earlier run has ended: its state is all there is to watch.
    auto stored = Stored(request->execution_id(), /*details=*/true);
    if (!stored.ok()) return ToGrpcStatus(stored.status());
    v1::WatchExecutionResponse update;
    *update.mutable_execution() = *std::move(stored);
    update.set_description("stored state");
    writer->Write(update);
    return grpc::Status::OK;
  }
  const std::optional<StreamPlace> place = StreamPlace::Take(open_watchers_, options_.max_execution_watchers);
  if (!place) {
    return {grpc::StatusCode::RESOURCE_EXHAUSTED,
            StrCat(options_.max_execution_watchers, " WatchExecution streams are open, the most this server takes")};
  }
  auto watcher = std::make_shared<Session::Watcher>();
  std::unique_lock lock(session->mutex);
  v1::WatchExecutionResponse current;
  *current.mutable_execution() = Snapshot(*session, /*details=*/true);
  current.set_description("current state");
  watcher->updates.Offer(std::move(current));
  session->watchers.push_back(watcher);
  while (!context->IsCancelled() && !session->closed) {
    std::optional<v1::WatchExecutionResponse> next = watcher->updates.Take();
    if (!next) {
      if (!session->Running()) break;  // the last update, the end, has been written
      session->changed.wait_for(lock, kWriterPoll);
      continue;
    }
    const v1::WatchExecutionResponse update = *std::move(next);
    lock.unlock();
    const bool written = writer->Write(update);
    lock.lock();
    if (!written) break;
  }
  session->watchers.erase(std::find(session->watchers.begin(), session->watchers.end(), watcher));
  return grpc::Status::OK;
}

}  // namespace tandem::server
