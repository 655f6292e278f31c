#include "client/admin_commands.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include "tandem/v1/scene.grpc.pb.h"

namespace tandem::client {
namespace {

// Every SQLite database file starts with these 16 bytes.
constexpr char kSqliteHeader[] = "SQLite format 3";  // and its terminating NUL

// A backup may take longer than one call's --timeout: the deadline is per MiB streamed, at least a minute.
constexpr double kMinBackupTimeoutS = 60.0;

int Backup(const GlobalOptions& options, const std::string& file) {
  const std::string partial = file + ".partial";
  std::ofstream out(partial, std::ios::binary | std::ios::trunc);
  if (!out) {
    std::cerr << "tandem: cannot write \"" << partial << "\"\n";
    return kExitInputError;
  }
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::milliseconds(static_cast<long>(std::max(options.timeout_s, kMinBackupTimeoutS) * 1000)));
  auto reader = v1::SceneService::NewStub(Channel(options))->BackupDatabase(&context, {});
  v1::BackupDatabaseResponse chunk;
  std::int64_t version = -1, expected = -1, written = 0;
  while (reader->Read(&chunk)) {
    if (expected < 0) {
      version = chunk.scene_version();
      expected = chunk.total_bytes();
    }
    out.write(chunk.data().data(), static_cast<std::streamsize>(chunk.data().size()));
    written += static_cast<std::int64_t>(chunk.data().size());
  }
  const grpc::Status status = reader->Finish();
  out.close();
  std::error_code ignored;
  if (!status.ok()) {
    std::filesystem::remove(partial, ignored);
    return ReportFailure("backup", status, options);
  }
  std::string header(sizeof kSqliteHeader, '\0');
  std::ifstream(partial, std::ios::binary).read(header.data(), static_cast<std::streamsize>(header.size()));
  if (!out || written != expected || header != std::string(kSqliteHeader, sizeof kSqliteHeader)) {
    std::cerr << "tandem: backup incomplete or not a database (" << written << " of " << expected
              << " bytes); nothing written to \"" << file << "\"\n";
    std::filesystem::remove(partial, ignored);
    return kExitCallFailed;
  }
  std::filesystem::rename(partial, file, ignored);
  if (ignored) {
    std::cerr << "tandem: cannot move the backup to \"" << file << "\": " << ignored.message() << "\n";
    return kExitInputError;
  }
  std::cout << "backed up scene version " << version << " (" << written << " bytes) to " << file << "\n";
  return kExitOk;
}

}  // namespace

void AddAdminCommands(CLI::App& app, const GlobalOptions& options, int& exit_code) {
  CLI::App* admin = app.add_subcommand("admin", "the server's storage (needs the admin role)");
  admin->require_subcommand(1);
  auto file = std::make_shared<std::string>();
  CLI::App* backup = admin->add_subcommand(
      "backup", "copy the server's whole database (scene and executions) to FILE, consistently, while it serves");
  backup->add_option("FILE", *file, "where to write the copy (replaced only once the copy is complete)")->required();
  backup->callback([&options, &exit_code, file] { exit_code = Backup(options, *file); });
}

}  // namespace tandem::client
