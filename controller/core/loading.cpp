#include "core/loading.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace demlab::ctl {

bool LoadRecord::add(const StepRecord& r) {
  if (r.index < static_cast<int>(steps_.size())) return false;
  steps_.push_back(r);
  assess(steps_.size() - 1);
  return true;
}

double LoadRecord::relative_settlement_mm(std::size_t k) const {
  if (steps_.empty() || k >= steps_.size()) return 0.0;
  return 1e3 * (steps_[k].settlement_m - steps_[0].settlement_m);
}

std::optional<double> LoadRecord::trend_before(std::size_t k) const {
  std::vector<double> rates;
  for (std::size_t q = k; q-- > 1 && static_cast<int>(rates.size()) < crit_.trend_window;) {
    if (!steps_[q].converged) continue;
    const double dp = steps_[q].load_kPa - steps_[q - 1].load_kPa;
    if (dp > 0) rates.push_back((steps_[q].settlement_m - steps_[q - 1].settlement_m) / dp);
  }
  if (static_cast<int>(rates.size()) < crit_.min_trend_steps) return std::nullopt;
  std::sort(rates.begin(), rates.end());
  const std::size_t n = rates.size();
  return n % 2 ? rates[n / 2] : 0.5 * (rates[n / 2 - 1] + rates[n / 2]);
}

void LoadRecord::assess(std::size_t k) {
  if (verdict_.detected || k == 0) return;
  const StepRecord& s = steps_[k];
  std::string reason;
  char buf[256];
  if (s.stopped) {
    std::snprintf(buf, sizeof buf, "settlement %.2f mm passed the stop limit during the hold", 1e3 * s.settlement_m);
    reason = buf;
  } else if (!s.converged) {
    const double dp = s.load_kPa - steps_[k - 1].load_kPa;
    const double rate = dp > 0 ? (s.settlement_m - steps_[k - 1].settlement_m) / dp : 0.0;
    const auto trend = trend_before(k);
    if (s.force_ratio < crit_.force_ratio_min) {
      std::snprintf(buf, sizeof buf, "no equilibrium within %d chunks; the grains carried %.0f %% of the target (limit %.0f %%)",
                    s.chunks, 100 * s.force_ratio, 100 * crit_.force_ratio_min);
      reason = buf;
    } else if (trend && *trend > 0 && rate > crit_.increment_factor * *trend) {
      std::snprintf(buf, sizeof buf,
                    "no equilibrium within %d chunks; settlement %.3f mm/kPa against an elastic trend of %.3f mm/kPa (limit %.1fx)",
                    s.chunks, 1e3 * rate, 1e3 * *trend, crit_.increment_factor);
      reason = buf;
    }
  }
  if (reason.empty()) return;
  verdict_.detected = true;
  verdict_.step_index = s.index;
  verdict_.load_after_kPa = s.load_kPa;
  verdict_.load_before_kPa = 0;
  for (std::size_t q = k; q-- > 0;)
    if (steps_[q].converged) {
      verdict_.load_before_kPa = steps_[q].load_kPa;
      break;
    }
  verdict_.settlement_mm = relative_settlement_mm(k);
  verdict_.reason = reason;
}

bool LoadRecord::finished() const {
  if (!verdict_.detected) return !steps_.empty() && steps_.back().stopped;
  return static_cast<int>(steps_.size()) - 1 - verdict_.step_index >= crit_.post_failure_steps || steps_.back().stopped;
}

void LoadRecord::truncate(std::size_t n) {
  if (steps_.size() > n) steps_.resize(n);
  verdict_ = FailureVerdict{};
  for (std::size_t k = 0; k < steps_.size(); ++k) assess(k);
}

std::string csv_header() {
  return "step,load_kPa,settlement_mm,converged,chunks,force_ratio,settlement_from_placement_mm,sim_time_s,first_chunk_mm,half_settle_chunks\n";
}

std::string csv_row(const LoadRecord& rec, std::size_t k) {
  const StepRecord& s = rec.steps()[k];
  char buf[384];
  std::snprintf(buf, sizeof buf, "%d,%.4f,%.5f,%d,%d,%.5f,%.5f,%.6f,%.6f,%.3f\n", s.index, s.load_kPa, rec.relative_settlement_mm(k),
                s.converged ? 1 : 0, s.chunks, s.force_ratio, 1e3 * s.settlement_m, s.sim_time_s, 1e3 * s.first_chunk_move_m,
                s.half_settle_chunks);
  return buf;
}

}  // namespace demlab::ctl
