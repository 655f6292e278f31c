// tandem-server: the Tandem planning service. Holds the cell's scene in SQLite and serves the tandem.v1
// API, gRPC health checking and server reflection. Stops gracefully on SIGTERM or SIGINT.

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/common/port_file.h"
#include "core/common/shipped_data.h"
#include "CLI/CLI.hpp"
#include "db/scene_store.h"
#include "server/access_service.h"
#include "server/call_log.h"
#include "server/metrics.h"
#include "server/metrics_endpoint.h"
#include "server/request_logging.h"
#include "server/scene_change_hub.h"
#include "server/execution_service.h"
#include "server/scene_service.h"
#include "core/process/robot_durations.h"
#include "core/robot/inverse_kinematics.h"
#include "server/planner_service.h"
#include "server/planning_limits.h"
#include "server/transport_security.h"
#include "server/readiness.h"
#include "server/robot_service.h"

namespace {

struct ServerOptions {
  std::string listen = "127.0.0.1:50051";
  std::string db_path;
  std::string log_level = "info";
  std::string log_format = "text";
  std::string metrics_listen;
  std::string metrics_port_file;
  int max_watchers = tandem::server::SceneService::kDefaultMaxWatchers;
  int path_cache_paths = static_cast<int>(tandem::action::kDefaultMaxCachedPaths);
  double safety_margin_m = tandem::action::kDefaultSafetyMargin;
  std::string port_file;
  std::string robot_urdf;
  int max_message_bytes = 16 * 1024 * 1024;
  double shutdown_grace_s = 5.0;
  double worker_timeout_s = 10.0;
  double auth_failure_burst = tandem::server::AuthFailureLimit{}.burst;
  double dispatch_timeout_s = tandem::server::ExecutionServiceOptions{}.dispatch_timeout_s;
  int max_execution_watchers = tandem::server::ExecutionServiceOptions{}.max_execution_watchers;
  int kept_ended_executions = tandem::server::ExecutionServiceOptions{}.kept_ended_executions;
  double readiness_interval_s = 2.0;
  std::string tokens_file;
  std::string tls_cert;
  std::string tls_key;
  std::string tls_client_ca;
  bool insecure = false;
  // Two plans at once: a PlanProcess at the synergy cap takes about 450 MB, and the shipped pod's limit is
  // 2 GiB (a container sees the node's cores, not its share of them).
  tandem::server::PlanningLimitsOptions planning;
};

// The embedded default: a file under the user's data directory, so a plain `tandem-server` keeps its scene.
std::string DefaultDatabasePath() {
  if (const char* xdg = std::getenv("XDG_DATA_HOME"); xdg && *xdg) return std::string(xdg) + "/tandem/tandem.db";
  if (const char* home = std::getenv("HOME"); home && *home) return std::string(home) + "/.local/share/tandem/tandem.db";
  return "tandem.db";
}

std::string DefaultRobotUrdf() { return tandem::ShippedDataFile(TANDEM_DATA_DIR_FROM_BINARY, "robot/ur5_track.urdf"); }

const std::vector<std::string> kServiceNames = {"tandem.v1.SceneService", "tandem.v1.PlannerService", "tandem.v1.RobotService",
                                                "tandem.v1.ExecutionService", "tandem.v1.AccessService"};

// The server's command-line options, into `options`, in four groups (AddServerOptions adds them all).
// Where it listens, its database and robot, its logs and metrics, its limits as a process.
void AddServingOptions(CLI::App& app, ServerOptions& options) {
  app.add_option("--listen", options.listen, "address to listen on (host:port; port 0 picks a free one)")
      ->envname("TANDEM_LISTEN")
      ->capture_default_str();
  app.add_option("--db", options.db_path, "SQLite scene database file (created when missing)")
      ->envname("TANDEM_DB")
      ->capture_default_str();
  app.add_option("--robot-urdf", options.robot_urdf, "URDF of the cell's robot")
      ->envname("TANDEM_ROBOT_URDF")
      ->capture_default_str();
  app.add_option("--port-file", options.port_file, "write the bound port to this file once serving");
  app.add_option("--log-level", options.log_level, "trace, debug, info, warn, error or off")
      ->envname("TANDEM_LOG_LEVEL")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  app.add_option("--log-format", options.log_format,
                 "text, or json: one JSON object per line (a call's record: request_id, method, peer, role, code, "
                 "latency_ms, message)")
      ->envname("TANDEM_LOG_FORMAT")
      ->check(CLI::IsMember({"text", "json"}))
      ->capture_default_str();
  app.add_option("--metrics-listen", options.metrics_listen,
                 "serve Prometheus metrics on http://ADDRESS/metrics (host:port; off when empty)")
      ->envname("TANDEM_METRICS_LISTEN");
  app.add_option("--metrics-port-file", options.metrics_port_file, "write the metrics port to this file once serving");
  app.add_option("--max-message-bytes", options.max_message_bytes, "largest request or response accepted")
      ->check(CLI::Range(1024, 1 << 30))
      ->capture_default_str();
  app.add_option("--shutdown-grace", options.shutdown_grace_s, "seconds in-flight calls get at shutdown")
      ->check(CLI::Range(0.0, 300.0))
      ->capture_default_str();
  app.add_option("--readiness-interval", options.readiness_interval_s,
                 "seconds between probes of the database; health is NOT_SERVING while it cannot be written")
      ->check(CLI::Range(0.05, 60.0))
      ->capture_default_str();
}

// Who may call it, and over what transport.
void AddAccessOptions(CLI::App& app, ServerOptions& options) {
  app.add_option("--tokens", options.tokens_file,
                 "file of callers' token hashes (and client certificate names) and their roles; see README")
      ->envname("TANDEM_TOKENS")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-cert", options.tls_cert, "the server's certificate chain (PEM); TLS with --tls-key")
      ->envname("TANDEM_TLS_CERT")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-key", options.tls_key, "the server's private key (PEM)")
      ->envname("TANDEM_TLS_KEY")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-client-ca", options.tls_client_ca,
                 "CA of the client certificates the server requires and verifies (mTLS)")
      ->envname("TANDEM_TLS_CLIENT_CA")
      ->check(CLI::ExistingFile);
  app.add_flag("--insecure", options.insecure,
               "allow a non-loopback address without TLS and tokens (a trusted, isolated network only)");
  app.add_option("--auth-failure-burst", options.auth_failure_burst,
                 "unknown tokens a peer address may present at once before its calls are refused (refilled at 2/s)")
      ->check(CLI::Range(1.0, 1e6))
      ->capture_default_str();
}

// The planners' bounds and the robot's safety margin.
void AddPlanningOptions(CLI::App& app, ServerOptions& options) {
  app.add_option("--max-concurrent-plans", options.planning.max_concurrent,
                 "PlanProcess, PlanAction and StartExecution calls planning at once (each may take ~450 MB); "
                 "more wait in a short queue, then get RESOURCE_EXHAUSTED")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--max-queued-plans", options.planning.max_waiting,
                 "planning calls that wait for a turn (at most --plan-queue-wait s) before RESOURCE_EXHAUSTED")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  app.add_option("--plan-queue-wait", options.planning.max_wait_s, "seconds a queued planning call waits for a turn")
      ->check(CLI::Range(0.0, 600.0))
      ->capture_default_str();
  app.add_option("--max-plan-seconds", options.planning.max_plan_seconds,
                 "the longest any planning call plans, whatever its budget or deadline")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  app.add_option("--path-cache-paths", options.path_cache_paths,
                 "paths PRECOMPUTED's cache keeps; past that the least recently used go")
      ->check(CLI::Range(1, 10000000))
      ->capture_default_str();
  app.add_option("--safety-margin", options.safety_margin_m,
                 "metres every planned robot trajectory keeps from obstacles, cubes and the human (not from the table "
                 "and the neighbouring cubes where it reaches down to a grasp or a place)")
      ->envname("TANDEM_SAFETY_MARGIN")
      ->check(CLI::Range(0.0, tandem::collision::kMaxSafetyMargin))
      ->capture_default_str();
}

// The streams it keeps open and the executions' workers.
void AddStreamOptions(CLI::App& app, ServerOptions& options) {
  app.add_option("--max-watchers", options.max_watchers, "WatchScene streams open at once; more get RESOURCE_EXHAUSTED")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--max-execution-watchers", options.max_execution_watchers,
                 "WatchExecution streams open at once; more get RESOURCE_EXHAUSTED")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  app.add_option("--worker-timeout", options.worker_timeout_s,
                 "seconds a worker whose stream dropped mid-task has to reconnect before its task fails")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--dispatch-timeout", options.dispatch_timeout_s,
                 "seconds (execution time) a dispatched task may wait for its worker to start it before it is taken "
                 "back and re-allocated; 0: never")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  app.add_option("--kept-ended-executions", options.kept_ended_executions,
                 "ended executions kept in memory (at most 10 min); older ones are read from the database")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
}

// Every command-line option of the server.
void AddServerOptions(CLI::App& app, ServerOptions& options) {
  AddServingOptions(app, options);
  AddAccessOptions(app, options);
  AddPlanningOptions(app, options);
  AddStreamOptions(app, options);
}

// The services' counters and gauges, read at each scrape.
void AddServiceMetrics(tandem::server::Metrics& metrics, tandem::server::PlannerService& planner_service,
                       tandem::server::WorldCache& worlds, tandem::server::SceneService& scene_service,
                       tandem::server::ExecutionService& execution_service,
                       tandem::server::PlanningLimits& planning_limits, tandem::server::ReadinessMonitor& readiness,
                       int max_watchers) {
  metrics.AddHistogram("tandem_planning_seconds", "The planners' own time of each plan they returned.",
                       "planner=\"process\"", &planner_service.process_planning_seconds());
  metrics.AddHistogram("tandem_planning_seconds", "The planners' own time of each plan they returned.",
                       "planner=\"action\"", &planner_service.action_planning_seconds());
  metrics.AddCounter("tandem_world_cache_hits_total", "Collision-world lookups answered from the cache.",
                     [&] { return static_cast<double>(worlds.hits()); });
  metrics.AddCounter("tandem_world_cache_misses_total", "Collision-world lookups that built the world.",
                     [&] { return static_cast<double>(worlds.misses()); });
  metrics.AddCounter("tandem_acm_samplings_total", "Allowed-collision matrices sampled (once per fixture change).",
                     [&] { return static_cast<double>(worlds.acm_samplings()); });
  metrics.AddCounter("tandem_path_cache_hits_total", "PRECOMPUTED movements replayed from the path cache.",
                     [&] { return static_cast<double>(planner_service.path_cache_statistics().hits); });
  metrics.AddCounter("tandem_path_cache_misses_total", "PRECOMPUTED movements with no stored path: planned online.",
                     [&] { return static_cast<double>(planner_service.path_cache_statistics().misses); });
  metrics.AddCounter("tandem_path_cache_fallbacks_total",
                     "PRECOMPUTED movements whose stored path collided in the current scene: planned online.",
                     [&] { return static_cast<double>(planner_service.path_cache_statistics().fallbacks); });
  metrics.AddCounter("tandem_path_cache_offline_paths_total", "Paths PRECOMPUTED's offline phases planned.",
                     [&] { return static_cast<double>(planner_service.path_cache_statistics().offline_paths); });
  metrics.AddCounter("tandem_path_cache_evictions_total", "Paths dropped from the path cache for its bound.",
                     [&] { return static_cast<double>(planner_service.path_cache_statistics().evictions); });
  metrics.AddGauge("tandem_path_cache_paths", "Paths the path cache stores now.",
                   [&] { return static_cast<double>(planner_service.path_cache_statistics().paths); });
  metrics.AddGauge("tandem_scene_watchers", "WatchScene streams open now.",
                   [&] { return static_cast<double>(scene_service.open_watchers()); });
  metrics.AddGauge("tandem_scene_watchers_max", "The cap on open WatchScene streams (--max-watchers).",
                   [max_watchers] { return static_cast<double>(max_watchers); });
  metrics.AddGauge("tandem_executions_running", "Executions running now.",
                   [&] { return static_cast<double>(execution_service.running_executions()); });
  metrics.AddGauge("tandem_executions_in_memory", "Executions held in memory, running or recently ended.",
                   [&] { return static_cast<double>(execution_service.sessions_in_memory()); });
  metrics.AddGauge("tandem_plans_running", "Planning calls planning now.",
                   [&] { return static_cast<double>(planning_limits.running()); });
  metrics.AddGauge("tandem_plans_waiting", "Planning calls waiting for a turn.",
                   [&] { return static_cast<double>(planning_limits.waiting()); });
  metrics.AddCounter("tandem_plans_refused_total", "Planning calls refused for want of a turn (RESOURCE_EXHAUSTED).",
                     [&] { return static_cast<double>(planning_limits.refused()); });
  metrics.AddGauge("tandem_database_writable", "1 while the scene database can be written, else 0.",
                   [&] { return readiness.writable() ? 1.0 : 0.0; });
}

// Why the server must not listen as `options` ask (TLS files that go together, plaintext beyond loopback);
// empty when it may.
std::string RefusedTransport(const ServerOptions& options, bool access_control) {
  if (options.tls_cert.empty() != options.tls_key.empty()) return "--tls-cert and --tls-key go together";
  if (!options.tls_client_ca.empty() && options.tls_cert.empty()) return "--tls-client-ca needs --tls-cert and --tls-key";
  const bool tls = !options.tls_cert.empty();
  if (!tandem::server::IsLoopbackAddress(options.listen) && !(tls && access_control) && !options.insecure) {
    return "refusing to listen on " + options.listen +
           " without TLS and callers' tokens: anyone on that network could edit the cell. Give --tls-cert, --tls-key "
           "and --tokens, listen on 127.0.0.1, or pass --insecure for a trusted, isolated network";
  }
  return {};
}

// The stop signals, blocked before anything can start a thread (gRPC starts its own as soon as credentials
// are made), so that only the sigwait in main receives them: a thread with them unblocked would take
// SIGTERM and end the process without its graceful shutdown. A file-size limit reached (a quota) is a
// write that fails, reported UNAVAILABLE and NOT_SERVING, not a server killed by SIGXFSZ.
sigset_t BlockStopSignals() {
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  std::signal(SIGXFSZ, SIG_IGN);
  return stop_signals;
}

// What the server needs before it opens anything: its callers' roles and its transport. The exit code
// (2) and the reason when they cannot be had.
struct Admission {
  std::optional<tandem::server::AccessControl> access;
  std::shared_ptr<grpc::ServerCredentials> credentials;
};
absl::StatusOr<Admission> AdmissionFor(const ServerOptions& options) {
  Admission admission;
  if (options.tokens_file.empty()) {
    admission.access.emplace();
  } else {
    auto access = tandem::server::AccessControl::FromTokensFile(options.tokens_file, {options.auth_failure_burst, 2.0});
    if (!access.ok()) return access.status();
    admission.access.emplace(*std::move(access));
  }
  if (const std::string refused = RefusedTransport(options, admission.access->enabled()); !refused.empty()) {
    return absl::InvalidArgumentError(refused);
  }
  auto credentials = tandem::server::ServerCredentialsFor(options.tls_cert, options.tls_key, options.tls_client_ca);
  if (!credentials.ok()) return credentials.status();
  admission.credentials = *std::move(credentials);
  return admission;
}

// The cell's stores and robot: the server's state, opened before any service.
struct CellState {
  std::unique_ptr<tandem::db::SceneStore> store;
  std::unique_ptr<tandem::db::ExecutionStore> executions;
  std::optional<tandem::robot::RobotModel> robot;
  std::shared_ptr<const tandem::robot::InverseKinematics> ik;
};
absl::StatusOr<CellState> OpenCellState(const ServerOptions& options) {
  CellState state;
  auto store = tandem::db::SceneStore::Open(options.db_path);
  if (!store.ok()) return store.status();
  state.store = *std::move(store);
  auto executions = tandem::db::ExecutionStore::Open(options.db_path);
  if (!executions.ok()) return executions.status();
  state.executions = *std::move(executions);
  auto robot = tandem::robot::RobotModel::FromUrdfFile(options.robot_urdf);
  if (!robot.ok())
    return absl::Status(robot.status().code(), "cannot load the robot model: " + robot.status().ToString());
  state.robot.emplace(*std::move(robot));
  state.ik = std::make_shared<const tandem::robot::InverseKinematics>(*state.robot);
  spdlog::info("robot {} from {}: {} joints, {} IK", state.robot->name(), options.robot_urdf, state.robot->num_joints(),
               tandem::robot::ToString(state.ik->method()));
  return state;
}

// The tandem.v1 services over the cell's state, built in the order they use each other.
class Services {
 public:
  Services(const ServerOptions& options, CellState& state, const tandem::server::AccessControl& access)
      : scene(*state.store, changes, *state.robot, access, options.max_watchers,
              static_cast<std::size_t>(options.max_message_bytes) / 2),
        worlds(*state.robot),
        estimates(*state.executions, *state.robot, state.ik, worlds),
        durations{
            [ik = state.ik](const tandem::model::Scene& s) { return tandem::process::RobotJointMotionDuration(ik, s); },
            estimates},
        limits(options.planning),
        safety{.margin_m = options.safety_margin_m, .sweep_allowance_m = tandem::action::kDefaultSweepAllowance},
        planner(*state.store, *state.executions, durations, *state.robot, state.ik, worlds, limits, access,
                static_cast<std::size_t>(options.path_cache_paths), safety),
        robot(*state.robot, state.ik, *state.store, worlds, access),
        execution(*state.store, *state.executions, scene, changes, durations, *state.robot, state.ik, worlds, limits,
                  access, ExecutionOptionsFor(options, safety)),
        access_service(access) {}

  void RegisterOn(grpc::ServerBuilder& builder) {
    builder.RegisterService(&scene);
    builder.RegisterService(&planner);
    builder.RegisterService(&robot);
    builder.RegisterService(&execution);
    builder.RegisterService(&access_service);
  }

  // Ends the streams that would otherwise hold a shutdown to its deadline: WatchScene, then the workers'
  // and WatchExecution's.
  void CloseStreams() {
    changes.Close();
    execution.Close();
  }

  tandem::server::SceneChangeHub changes;
  tandem::server::SceneService scene;
  tandem::server::WorldCache worlds;
  tandem::server::DurationEstimates estimates;
  const tandem::server::MosaicDurations durations;
  tandem::server::PlanningLimits limits;
  const tandem::collision::SafetyMargin safety;
  tandem::server::PlannerService planner;
  tandem::server::RobotService robot;
  tandem::server::ExecutionService execution;
  tandem::server::AccessService access_service;

 private:
  static tandem::server::ExecutionServiceOptions ExecutionOptionsFor(const ServerOptions& options,
                                                                     const tandem::collision::SafetyMargin& safety) {
    tandem::server::ExecutionServiceOptions execution_options;
    execution_options.worker_timeout_s = options.worker_timeout_s;
    execution_options.dispatch_timeout_s = options.dispatch_timeout_s;
    execution_options.max_execution_watchers = options.max_execution_watchers;
    execution_options.kept_ended_executions = options.kept_ended_executions;
    execution_options.safety = safety;
    return execution_options;
  }
};

// The gRPC server: the services, health checking, reflection, and the call log and metrics of every call.
// Null when it cannot listen; `bound_port` is the port it took.
std::unique_ptr<grpc::Server> BuildServer(const ServerOptions& options, const Admission& admission, Services& services,
                                          tandem::server::Metrics& metrics, int& bound_port) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen, admission.credentials, &bound_port);
  builder.SetMaxReceiveMessageSize(options.max_message_bytes);
  builder.SetMaxSendMessageSize(options.max_message_bytes);
  services.RegisterOn(builder);
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
  interceptors.push_back(std::make_unique<tandem::server::RequestLoggingFactory>(*admission.access, &metrics));
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || bound_port == 0) return nullptr;
  return server;
}

// The metrics endpoint (--metrics-listen) and its port file, or none when not asked for.
absl::StatusOr<std::unique_ptr<tandem::server::MetricsEndpoint>> StartMetrics(const ServerOptions& options,
                                                                              tandem::server::Metrics& metrics) {
  if (options.metrics_listen.empty()) return nullptr;
  auto endpoint = tandem::server::MetricsEndpoint::Start(options.metrics_listen, metrics);
  if (!endpoint.ok()) return endpoint.status();
  spdlog::info("metrics on http://{}/metrics (port {})", options.metrics_listen, (*endpoint)->port());
  if (!options.metrics_port_file.empty() && !tandem::WritePortFile(options.metrics_port_file, (*endpoint)->port())) {
    return absl::UnavailableError("cannot write port file " + options.metrics_port_file);
  }
  return endpoint;
}

}  // namespace

int main(int argc, char** argv) {
  sigset_t stop_signals = BlockStopSignals();
  ServerOptions options;
  options.db_path = DefaultDatabasePath();
  options.robot_urdf = DefaultRobotUrdf();
  CLI::App app{"tandem-server: gRPC planning service for human-robot collaborative work cells"};
  AddServerOptions(app, options);
  CLI11_PARSE(app, argc, argv);
  tandem::server::LogFormat log_format = tandem::server::LogFormat::kText;
  tandem::server::ParseLogFormat(options.log_format, &log_format);
  tandem::server::ConfigureLogging(log_format, options.log_level);

  auto admission = AdmissionFor(options);
  if (!admission.ok()) {
    spdlog::critical("{}", std::string(admission.status().message()));
    return 2;
  }
  auto state = OpenCellState(options);
  if (!state.ok()) {
    spdlog::critical("{}", state.status().ToString());
    return 1;
  }
  Services services(options, *state, *admission->access);
  tandem::server::Metrics metrics;
  int bound_port = 0;
  std::unique_ptr<grpc::Server> server = BuildServer(options, *admission, services, metrics, bound_port);
  if (!server) {
    spdlog::critical("cannot listen on {} (address in use or invalid?)", options.listen);
    return 1;
  }
  auto readiness = std::make_unique<tandem::server::ReadinessMonitor>(
      *state->store, *server->GetHealthCheckService(), kServiceNames,
      std::chrono::milliseconds(static_cast<int64_t>(options.readiness_interval_s * 1000)));
  AddServiceMetrics(metrics, services.planner, services.worlds, services.scene, services.execution, services.limits,
                    *readiness, options.max_watchers);
  auto metrics_endpoint = StartMetrics(options, metrics);
  if (!metrics_endpoint.ok()) {
    spdlog::critical("{}", std::string(metrics_endpoint.status().message()));
    server->Shutdown();
    return 1;
  }
  const bool tls = !options.tls_cert.empty();
  spdlog::info("tandem-server listening on port {} ({}, {}, {}), scene database {}", bound_port, options.listen,
               tls ? (options.tls_client_ca.empty() ? "TLS" : "mutual TLS") : "plaintext",
               admission->access->enabled() ? "callers need a role" : "every caller is admin", options.db_path);
  if (!options.port_file.empty() && !tandem::WritePortFile(options.port_file, bound_port)) {
    spdlog::critical("cannot write port file {}", options.port_file);
    server->Shutdown();
    return 1;
  }

  int received = 0;
  sigwait(&stop_signals, &received);
  spdlog::info("received {}, shutting down (grace {} s)", received == SIGTERM ? "SIGTERM" : "SIGINT",
               options.shutdown_grace_s);
  metrics_endpoint->reset();
  readiness.reset();
  server->GetHealthCheckService()->Shutdown();
  services.CloseStreams();
  server->Shutdown(std::chrono::system_clock::now() +
                   std::chrono::milliseconds(static_cast<int64_t>(options.shutdown_grace_s * 1000)));
  server->Wait();
  spdlog::info("tandem-server stopped");
  return 0;
}
