#include "client/gantt.h"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "client/table.h"

namespace tandem::client {

std::string ShortName(const std::string& value) {
  const std::string prefix = "PickPlace_";
  return value.rfind(prefix, 0) == 0 ? value.substr(prefix.size()) : value;
}

std::string Window(const v1::TimeInterval& interval) {
  // Appended piece by piece: GCC 12 at -O3 warns falsely (-Wrestrict) on the chain of operator+.
  std::string text = "[";
  text += FormatNumber(interval.lower_s(), 1);
  text += ", ";
  text += std::isfinite(interval.upper_s()) ? FormatNumber(interval.upper_s(), 1) : std::string("inf");
  text += "]";
  return text;
}

// One row per worker: each token drawn over its expected span, its label inside when it fits.
void PrintGantt(const v1::ProcessPlan& plan, double makespan, std::ostream& out, const std::string& title) {
  const int width = 100;
  const double scale = makespan > 0 ? width / makespan : 1.0;
  out << "Gantt (" << title << ", 1 column = " << FormatNumber(1.0 / scale, 2) << " s)\n";
  for (const auto& timeline : plan.timelines()) {
    if (timeline.worker_id().empty()) continue;
    std::string row(width, ' ');
    for (const auto& token : timeline.tokens()) {
      const int begin = std::clamp(static_cast<int>(std::round(token.expected_start_s() * scale)), 0, width - 1);
      const int end = std::clamp(static_cast<int>(std::round(token.expected_end_s() * scale)), begin + 1, width);
      row[begin] = '|';
      for (int c = begin + 1; c < end; ++c) row[c] = '-';
      const std::string label = ShortName(token.value());
      if (static_cast<int>(label.size()) < end - begin - 1) row.replace(begin + 1, label.size(), label);
    }
    std::string name = timeline.worker_id();
    name.resize(8, ' ');
    out << name << row << "|\n";
  }
  out << std::string(8, ' ') << "0" << std::string(width - 1, ' ') << FormatNumber(makespan, 1) << " s\n";
}

void WriteSvg(const v1::ProcessPlan& plan, double makespan, const std::string& file) {
  const double width = 1000;
  const double row_height = 40;
  const double left = 80;
  const double scale = makespan > 0 ? width / makespan : 1.0;
  int rows = 0;
  for (const auto& timeline : plan.timelines()) rows += timeline.worker_id().empty() ? 0 : 1;
  std::ofstream out(file);
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << left + width + 20 << "\" height=\""
      << rows * row_height + 50 << "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  int row = 0;
  for (const auto& timeline : plan.timelines()) {
    if (timeline.worker_id().empty()) continue;
    const double y = 10 + row * row_height;
    out << "<text x=\"5\" y=\"" << y + 22 << "\">" << timeline.worker_id() << "</text>\n";
    for (const auto& token : timeline.tokens()) {
      const double x = left + token.expected_start_s() * scale;
      const double w = std::max(1.0, (token.expected_end_s() - token.expected_start_s()) * scale);
      // The flexible window of the end, as a faint bar behind the expected span.
      const double window_end = std::isfinite(token.end().upper_s()) ? token.end().upper_s() : makespan;
      out << "<rect x=\"" << left + token.start().lower_s() * scale << "\" y=\"" << y + 26 << "\" width=\""
          << std::max(1.0, (window_end - token.start().lower_s()) * scale) << "\" height=\"4\" fill=\"#ccc\"/>\n";
      out << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"" << w << "\" height=\"24\" fill=\""
          << (timeline.worker_id() == "human" ? "#9ecae1" : "#fdae6b") << "\" stroke=\"#333\"/>\n";
      out << "<text x=\"" << x + 2 << "\" y=\"" << y + 16 << "\">" << ShortName(token.value()) << "</text>\n";
    }
    ++row;
  }
  const double axis = 10 + rows * row_height + 10;
  out << "<line x1=\"" << left << "\" y1=\"" << axis << "\" x2=\"" << left + width << "\" y2=\"" << axis
      << "\" stroke=\"#333\"/>\n";
  for (int tick = 0; tick <= 10; ++tick) {
    const double t = makespan * tick / 10.0;
    out << "<text x=\"" << left + t * scale - 8 << "\" y=\"" << axis + 14 << "\">" << FormatNumber(t, 0) << "</text>\n";
  }
  out << "</svg>\n";
}

}  // namespace tandem::client
