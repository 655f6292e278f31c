#pragma once
// What the experiment drivers (task_planning, action_planning) share: their command line, reading a scene
// file the way the server does, and the statistics and number formatting of their tables.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <numeric>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/str_cat.h"
#include "core/model/scene.h"
#include "proto/convert/json_files.h"

namespace tandem::bench {

struct DriverArguments {
  std::string data_dir = "data";
  std::string out_file;
  std::string markdown_file;
  bool quick = false;
};

// --data DIR --out FILE.json --markdown FILE.md [--quick]; nullopt (usage printed) on anything else.
inline std::optional<DriverArguments> ParseDriverArguments(int argc, char** argv, const std::string& name) {
  DriverArguments arguments;
  arguments.out_file = "bench/results/" + name + ".json";
  arguments.markdown_file = "bench/results/" + name + ".md";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--data" && i + 1 < argc) arguments.data_dir = argv[++i];
    else if (arg == "--out" && i + 1 < argc) arguments.out_file = argv[++i];
    else if (arg == "--markdown" && i + 1 < argc) arguments.markdown_file = argv[++i];
    else if (arg == "--quick") arguments.quick = true;
    else {
      std::cerr << "usage: " << name << "_bench --data DIR --out FILE.json --markdown FILE.md [--quick]\n";
      return std::nullopt;
    }
  }
  return arguments;
}

// data/scenes/NAME.json through the protobuf JSON mapping and the server's conversion.
inline absl::StatusOr<model::Scene> LoadScene(const std::string& data_dir, const std::string& name) {
  return convert::ReadSceneFile(data_dir + "/scenes/" + name + ".json");
}

inline double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

inline double Mean(const std::vector<double>& values) {
  return values.empty() ? 0.0 : std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
}

// The sample standard deviation; 0 below two values.
inline double Stdev(const std::vector<double>& values) {
  if (values.size() < 2) return 0.0;
  const double mean = Mean(values);
  double sum = 0.0;
  for (double v : values) sum += (v - mean) * (v - mean);
  return std::sqrt(sum / static_cast<double>(values.size() - 1));
}

// `value` in fixed notation with `decimals` places, for JSON and tables.
inline std::string Number(double value, int decimals = 3) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(decimals);
  out << value;
  return out.str();
}

}  // namespace tandem::bench
