#pragma once
// Gantt charts of worker timelines (a plan's expected schedule, or what an execution did): in the terminal
// and as SVG. Each token is drawn over [expected_start_s, expected_end_s].

#include <ostream>
#include <string>

#include "tandem/v1/process.pb.h"

namespace tandem::client {

// "PickPlace_B2" -> "B2": the label a chart has room for.
std::string ShortName(const std::string& value);
// "[lower, upper]" with "inf" for an open end.
std::string Window(const v1::TimeInterval& interval);
void PrintGantt(const v1::ProcessPlan& plan, double makespan, std::ostream& out,
                const std::string& title = "expected schedule");
// The tokens over their expected spans, their flexible windows as faint bars behind them.
void WriteSvg(const v1::ProcessPlan& plan, double makespan, const std::string& file);

}  // namespace tandem::client
