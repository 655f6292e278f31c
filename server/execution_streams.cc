#include "server/execution_service.h"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include "server/execution_session.h"
#include "server/serial_writes.h"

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
  if (auto s = RecordGrasp(session, *event); !s.ok()) return ToGrpcStatus(s);
  if (auto s = session.executive->Report(*event); !s.ok()) {
    ReleaseStoppedGrasps(session);
    return ToGrpcStatus(s);
  }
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

absl::Status ExecutionService::RecordGrasp(Session& session, const execution::WorkerEvent& event) {
  if (event.kind != execution::WorkerEventKind::kStarted || !session.actions.count(event.task_id)) {
    return absl::OkStatus();
  }
  const std::optional<execution::PlannedPick> pick = session.action_planner->PickOf(event.task_id);
  if (!pick) return absl::OkStatus();
  // Checked as the report will be: a report that is refused records nothing.
  if (auto s = session.executive->Check(event, session.clock->NowS()); !s.ok()) return s;
  absl::Status grasped =
      scene_.RecordObjectState(pick->object_id, model::ObjectState::kFree, model::ObjectState::kGrasped);
  if (grasped.code() == absl::StatusCode::kUnavailable) {
    return absl::UnavailableError(StrCat("cube ", Quoted(pick->object_id), " cannot be recorded as grasped (",
                                         grasped.message(), "); the report was not taken: send it again"));
  }
  if (!grasped.ok()) return grasped;
  session.grasped[event.task_id] = pick->object_id;
  return absl::OkStatus();
}

void ExecutionService::ReleaseStoppedGrasps(Session& session) {
  if (session.grasped.empty()) return;
  std::map<std::string, execution::TaskStatus> status;
  for (const execution::TaskProgress& task : session.executive->Progress()) status[task.task_id] = task.status;
  for (auto it = session.grasped.begin(); it != session.grasped.end();) {
    const execution::TaskStatus now = status.at(it->first);
    if (now == execution::TaskStatus::kDone) {
      it = session.grasped.erase(it);  // placed by its effect
      continue;
    }
    if (now == execution::TaskStatus::kRunning) {
      ++it;
      continue;
    }
    const absl::Status released =
        scene_.RecordObjectState(it->second, model::ObjectState::kGrasped, model::ObjectState::kFree);
    if (!released.ok() && released.code() != absl::StatusCode::kFailedPrecondition &&
        released.code() != absl::StatusCode::kNotFound) {
      spdlog::warn("execution {}: cube {} of {} stays GRASPED for now: {}", session.id, it->second, it->first,
                   released.ToString());
      ++it;  // tried again at the next step
      continue;
    }
    it = session.grasped.erase(it);  // free again, or someone recorded where it is
  }
}

void ExecutionService::Answer(Session& session, const std::string& worker_id, v1::ConnectWorkerResponse answer) {
  Session::Worker& worker = session.workers[worker_id];
  // Before a stop: the report that ended the execution is answered, then the stream is told to stop.
  const auto stop = std::find_if(worker.outbox.begin(), worker.outbox.end(),
                                 [](const v1::ConnectWorkerResponse& m) { return m.stop(); });
  worker.outbox.insert(stop, std::move(answer));
  session.Changed();
}

void ExecutionService::Resend(Session& session, const std::string& worker_id) {
  Session::Worker& worker = session.workers[worker_id];
  // What the old stream had queued or written may never have arrived: its dispatches are sent again; its
  // answers were for that stream (a report sent again is answered again).
  worker.outbox.clear();
  if (session.stop_sent) {
    // Ended: the stop may have gone to the old stream, unread (a half-open peer), and it is all a worker
    // needs now. Without it a worker that reconnects after the end waits for good.
    worker.outbox.push_back(StopMessage(session));
    session.Changed();
    return;
  }
  std::vector<const std::pair<std::uint64_t, v1::ConnectWorkerResponse>*> pending;
  for (const execution::TaskProgress& task : session.executive->Progress()) {
    if (task.worker_id != worker_id || task.status != execution::TaskStatus::kDispatched) continue;
    if (auto sent = session.dispatched.find(task.task_id); sent != session.dispatched.end()) pending.push_back(&sent->second);
  }
  std::sort(pending.begin(), pending.end(), [](const auto* a, const auto* b) { return a->first < b->first; });
  for (const auto* dispatch : pending) worker.outbox.push_back(dispatch->second);
  session.Changed();
}

SerialExecutor::SerialExecutor() {
  thread_ = std::thread([this] {
    std::unique_lock lock(mutex_);
    while (true) {
      ready_.wait(lock, [&] { return stopping_ || !tasks_.empty(); });
      if (tasks_.empty()) return;  // stopping, and everything queued has run
      std::function<void()> task = std::move(tasks_.front());
      tasks_.pop_front();
      lock.unlock();
      task();
      lock.lock();
    }
  });
}

SerialExecutor::~SerialExecutor() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  ready_.notify_all();
  thread_.join();
}

void SerialExecutor::Post(std::function<void()> task) {
  {
    std::lock_guard lock(mutex_);
    tasks_.push_back(std::move(task));
  }
  ready_.notify_all();
}

namespace {

// A refused stream is a reactor that finishes at once.
template <typename Reactor>
class Refused final : public Reactor {
 public:
  explicit Refused(grpc::Status status) { this->Finish(std::move(status)); }
  void OnDone() override { delete this; }
};

}  // namespace

// One worker's stream. Its messages are handled in order on the service's report executor (a report may
// plan a robot action); what the session queues for the worker is written as the session wakes the stream.
// Locks: the session's mutex before the reactor's own. It deletes itself once gRPC is done with it and no
// handling of its messages is queued.
class ExecutionService::WorkerReactor final
    : public grpc::ServerBidiReactor<v1::ConnectWorkerRequest, v1::ConnectWorkerResponse> {
 public:
  WorkerReactor(ExecutionService& service, grpc::CallbackServerContext* context, StreamPlace place)
      : service_(service), context_(context), place_(std::move(place)) {
    StartSendInitialMetadata();  // the stream is taken: the worker may wait for this before it reports
    StartRead(&reading_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      Queue([this] { ReadEnded(); });
      return;
    }
    Queue([this, message = reading_] { Take(message); });
  }

  void OnWriteDone(bool ok) override {
    const std::shared_ptr<Session> session = Attached();
    std::lock_guard session_lock(session->mutex);
    std::lock_guard lock(mutex_);
    if (writes_.WriteDone(ok)) WriteNextHeld(*session);
  }

  void OnCancel() override {
    const std::shared_ptr<Session> session = Attached();
    std::unique_lock<std::mutex> session_lock;
    if (session) session_lock = std::unique_lock(session->mutex);
    std::lock_guard lock(mutex_);
    FinishLocked(grpc::Status::CANCELLED);
  }

  void OnDone() override {
    bool idle = false;
    {
      std::lock_guard lock(mutex_);
      done_ = true;
      idle = queued_ == 0;
    }
    if (idle) Release();
  }

 private:
  // Runs `task` on the report executor, keeping this reactor until it has run.
  void Queue(std::function<void()> task) {
    {
      std::lock_guard lock(mutex_);
      ++queued_;
    }
    service_.reports_.Post([this, task = std::move(task)] {
      task();
      bool last = false;
      {
        std::lock_guard lock(mutex_);
        last = --queued_ == 0 && done_;
      }
      if (last) Release();
    });
  }

  // gRPC is done with the stream and no handling is queued: the session forgets it (a handling may have
  // attached it after gRPC ended it), then it is deleted.
  void Release() {
    if (const std::shared_ptr<Session> session = Attached()) {
      std::lock_guard session_lock(session->mutex);
      Disconnect(*session);
    }
    delete this;
  }

  std::shared_ptr<Session> Attached() {
    std::lock_guard lock(mutex_);
    return session_;
  }

  bool Replaced(const Session& session) const {
    const auto worker = session.workers.find(worker_id_);
    return worker == session.workers.end() || worker->second.stream != stream_;
  }

  // The first message names the execution and the worker: this stream becomes that worker's, replacing
  // an earlier one (half-open, or about to close), and gets the dispatches it has not started.
  grpc::Status Attach(const v1::ConnectWorkerRequest& first) {
    if (first.worker_id().empty()) return {grpc::StatusCode::INVALID_ARGUMENT, "worker_id: the first message must name the worker"};
    const std::shared_ptr<Session> session = service_.Find(first.execution_id());
    if (!session) return {grpc::StatusCode::NOT_FOUND, StrCat("execution ", Quoted(first.execution_id()), " not found")};
    const std::string& worker_id = first.worker_id();
    std::lock_guard session_lock(session->mutex);
    const bool in_model = std::any_of(session->model.workers.begin(), session->model.workers.end(),
                                      [&](const model::Worker& w) { return w.id == worker_id; });
    if (!in_model) {
      return {grpc::StatusCode::INVALID_ARGUMENT,
              StrCat("worker_id: ", Quoted(worker_id), " is not a worker of execution ", session->id, "'s model")};
    }
    const Caller caller = service_.access_.Identify(*context_);
    if (grpc::Status denied = AccessControl::RequireWorker(caller, worker_id); !denied.ok()) return denied;
    Session::Worker& worker = session->workers[worker_id];
    // A worker id is bound to the credentials that first connected it: another caller's stream (an HMI's
    // token) cannot take over the robot, or report its tasks; an admin can.
    if (!worker.bound_to.empty() && worker.bound_to != caller.name && caller.role < Role::kAdmin) {
      return {grpc::StatusCode::PERMISSION_DENIED,
              StrCat("worker_id: ", Quoted(worker_id), " is bound to the credentials of ", Escaped(worker.bound_to, 64, false),
                     " for execution ", session->id)};
    }
    if (worker.bound_to.empty()) worker.bound_to = caller.name;
    if (worker.connected) {
      spdlog::warn("execution {}: worker {} reconnected; its earlier stream is closed", session->id, worker_id);
    }
    std::function<void()> earlier = std::move(worker.wake);
    {
      std::lock_guard lock(mutex_);
      session_ = session;
      worker_id_ = worker_id;
      stream_ = ++worker.stream;
    }
    worker.connected = true;
    worker.disconnected_at.reset();
    worker.wake = [this, raw = session.get()] { WriteNextLocked(*raw); };
    if (earlier) earlier();  // the replaced stream sees it is replaced and ends
    service_.Resend(*session, worker_id);
    return grpc::Status::OK;
  }

  // Handles a message and answers it after everything it caused is queued: an acknowledgement when it
  // asks for one, a rejection whenever it was not taken (the stream stays open). Then reads the next.
  void Take(const v1::ConnectWorkerRequest& request) {
    if (!Attached()) {
      if (grpc::Status attached = Attach(request); !attached.ok()) {
        std::lock_guard lock(mutex_);
        FinishLocked(attached);
        return;
      }
    }
    const std::shared_ptr<Session> session = Attached();
    {
      std::lock_guard session_lock(session->mutex);
      if (Replaced(*session)) return;
      {
        // Nothing is written while the message is handled: the answer goes before any stop it causes.
        std::lock_guard lock(mutex_);
        handling_ = true;
      }
      const grpc::Status handled = service_.HandleReport(*session, worker_id_, request);
      v1::ConnectWorkerResponse answer;
      if (!handled.ok()) {
        answer.mutable_rejected()->set_sequence(request.sequence());
        answer.mutable_rejected()->set_code(static_cast<int>(handled.error_code()));
        answer.mutable_rejected()->set_message(handled.error_message());
        service_.Answer(*session, worker_id_, std::move(answer));
      } else if (request.sequence() > 0) {
        answer.set_acknowledged_sequence(request.sequence());
        service_.Answer(*session, worker_id_, std::move(answer));
      }
      std::lock_guard lock(mutex_);
      handling_ = false;
      WriteNextHeld(*session);
    }
    std::lock_guard lock(mutex_);
    if (!writes_.finished()) StartRead(&reading_);
  }

  // The worker closed its side, or the stream broke: what is queued for it waits for its next stream.
  void ReadEnded() {
    const std::shared_ptr<Session> session = Attached();
    std::unique_lock<std::mutex> session_lock;
    if (session) {
      session_lock = std::unique_lock(session->mutex);
      Disconnect(*session);
    }
    std::lock_guard lock(mutex_);
    reading_done_ = true;
    if (!session) {
      FinishLocked({grpc::StatusCode::INVALID_ARGUMENT, "the stream closed before its first message"});
    } else if (Replaced(*session)) {
      FinishLocked({grpc::StatusCode::ABORTED, StrCat("worker ", worker_id_, " connected to execution ", session->id,
                                                      " on a newer stream, which replaces this one")});
    } else {
      FinishLocked(grpc::Status::OK);
    }
  }

  // The worker's stream is no longer this one: a drop mid-execution starts its reconnect timeout. Holds the
  // session's mutex.
  void Disconnect(Session& session) {
    if (disconnected_ || Replaced(session)) return;
    disconnected_ = true;
    Session::Worker& worker = session.workers[worker_id_];
    worker.connected = false;
    worker.wake = nullptr;
    if (session.Running()) worker.disconnected_at = std::chrono::steady_clock::now();
  }

  // Writes the next message of the worker's outbox, or ends the stream (replaced, the server closing, the
  // stop written). Holds the session's mutex; takes the reactor's.
  void WriteNextLocked(Session& session) {
    std::lock_guard lock(mutex_);
    WriteNextHeld(session);
  }
  // WriteNextLocked with the reactor's mutex held too.
  void WriteNextHeld(Session& session) {
    if (!writes_.ready() || handling_) return;
    if (stop_written_) {
      // Nothing follows a stop; the stream stays open until the worker closes its side (a message it sends
      // meanwhile finds the stream open), or the server closes.
      if (session.closed || reading_done_) FinishLocked(grpc::Status::OK);
      return;
    }
    if (Replaced(session)) {
      FinishLocked({grpc::StatusCode::ABORTED, StrCat("worker ", worker_id_, " connected to execution ", session.id,
                                                      " on a newer stream, which replaces this one")});
      return;
    }
    Session::Worker& worker = session.workers[worker_id_];
    if (!worker.outbox.empty()) {
      stop_written_ = worker.outbox.front().stop();
      writes_.Write(std::move(worker.outbox.front()));
      worker.outbox.pop_front();
      return;
    }
    if (session.closed || reading_done_) FinishLocked(grpc::Status::OK);
  }

  // Holds mutex_.
  void FinishLocked(grpc::Status status) { writes_.Finish(std::move(status)); }

  ExecutionService& service_;
  grpc::CallbackServerContext* const context_;
  const StreamPlace place_;
  v1::ConnectWorkerRequest reading_;  // the read in flight's; copied out before the next read
  std::mutex mutex_;
  std::shared_ptr<Session> session_;  // once attached
  std::string worker_id_;
  std::uint64_t stream_ = 0;  // this stream's number among the worker's
  SerialWrites<v1::ConnectWorkerResponse, WorkerReactor> writes_{*this};
  bool reading_done_ = false;
  bool disconnected_ = false;
  bool handling_ = false;  // a message of it is being handled
  bool stop_written_ = false;
  int queued_ = 0;     // handlings queued on the report executor
  bool done_ = false;  // gRPC is done with it
};

// One WatchExecution stream: the current state, then the latest update each time the session wakes it
// (a slow reader skips to the newest), until the execution has ended and its last update is written.
// Everything it holds is guarded by the session's mutex, which its wake is called under.
class ExecutionService::WatchReactor final : public grpc::ServerWriteReactor<v1::WatchExecutionResponse> {
 public:
  WatchReactor(const ExecutionService& service, std::shared_ptr<Session> session, StreamPlace place)
      : session_(std::move(session)), place_(std::move(place)), watcher_(std::make_shared<Session::Watcher>()) {
    std::lock_guard lock(session_->mutex);
    v1::WatchExecutionResponse current;
    *current.mutable_execution() = service.Snapshot(*session_, /*details=*/true);
    current.set_description("current state");
    watcher_->updates.Offer(std::move(current));
    watcher_->wake = [this] { WriteNextLocked(); };
    session_->watchers.push_back(watcher_);
    WriteNextLocked();
  }

  void OnWriteDone(bool ok) override {
    std::lock_guard lock(session_->mutex);
    if (writes_.WriteDone(ok)) WriteNextLocked();
  }

  void OnCancel() override {
    std::lock_guard lock(session_->mutex);
    writes_.Finish(grpc::Status::CANCELLED);
  }

  void OnDone() override {
    {
      std::lock_guard lock(session_->mutex);
      auto& watchers = session_->watchers;
      watchers.erase(std::remove(watchers.begin(), watchers.end(), watcher_), watchers.end());
    }
    delete this;
  }

 private:
  void WriteNextLocked() {
    if (!writes_.ready()) return;
    if (std::optional<v1::WatchExecutionResponse> next = watcher_->updates.Take()) {
      writes_.Write(*std::move(next));
      return;
    }
    // Everything up to the end has been written, or the server is closing.
    if (!session_->Running() || session_->closed) writes_.Finish(grpc::Status::OK);
  }

  const std::shared_ptr<Session> session_;
  const StreamPlace place_;
  const std::shared_ptr<Session::Watcher> watcher_;
  SerialWrites<v1::WatchExecutionResponse, WatchReactor> writes_{*this};
};

grpc::ServerBidiReactor<v1::ConnectWorkerRequest, v1::ConnectWorkerResponse>* ExecutionService::ConnectWorker(
    grpc::CallbackServerContext* context) {
  using Bidi = grpc::ServerBidiReactor<v1::ConnectWorkerRequest, v1::ConnectWorkerResponse>;
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.ExecutionService/ConnectWorker"); !denied.ok()) {
    return new Refused<Bidi>(denied);
  }
  std::optional<StreamPlace> place = StreamPlace::Take(open_worker_streams_, options_.max_worker_streams);
  if (!place) {
    return new Refused<Bidi>({grpc::StatusCode::RESOURCE_EXHAUSTED,
                              StrCat(options_.max_worker_streams, " ConnectWorker streams are open, the most this server takes")});
  }
  return new WorkerReactor(*this, context, *std::move(place));
}

grpc::ServerWriteReactor<v1::WatchExecutionResponse>* ExecutionService::WatchExecution(
    grpc::CallbackServerContext* context, const v1::WatchExecutionRequest* request) {
  using Writer = grpc::ServerWriteReactor<v1::WatchExecutionResponse>;
  if (grpc::Status denied = access_.Require(*context, "/tandem.v1.ExecutionService/WatchExecution"); !denied.ok()) {
    return new Refused<Writer>(denied);
  }
  const std::shared_ptr<Session> session = Find(request->execution_id());
  if (!session) {
    // An execution of an earlier run has ended: its state is all there is to watch.
    auto stored = Stored(request->execution_id(), /*details=*/true);
    if (!stored.ok()) return new Refused<Writer>(ToGrpcStatus(stored.status()));
    class Once final : public Writer {
     public:
      explicit Once(v1::WatchExecutionResponse update) : update_(std::move(update)) {
        StartWriteAndFinish(&update_, grpc::WriteOptions(), grpc::Status::OK);
      }
      void OnDone() override { delete this; }

     private:
      v1::WatchExecutionResponse update_;
    };
    v1::WatchExecutionResponse update;
    *update.mutable_execution() = *std::move(stored);
    update.set_description("stored state");
    return new Once(std::move(update));
  }
  std::optional<StreamPlace> place = StreamPlace::Take(open_watchers_, options_.max_execution_watchers);
  if (!place) {
    return new Refused<Writer>({grpc::StatusCode::RESOURCE_EXHAUSTED,
                                StrCat(options_.max_execution_watchers,
                                       " WatchExecution streams are open, the most this server takes")});
  }
  return new WatchReactor(*this, session, *std::move(place));
}

}  // namespace tandem::server
