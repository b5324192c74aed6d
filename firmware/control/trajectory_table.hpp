// firmware/control/trajectory_table.hpp: a sampled trajectory (rows t, alpha, beta, gamma) held
// in fixed storage and interpolated by a natural cubic spline per axis, so q, qdot and qddot are
// continuous (qddot piecewise linear) and every sample is exact at the knots.
//
// Loading validates the rows and solves the spline's tridiagonal system once (Thomas algorithm,
// O(n), in the fixed storage). It never runs whole inside a control cycle: the controller node
// builds an uploaded table with start_build() and build(rows) a bounded number of rows per cycle
// (each row one unit of each of the three O(n) passes: check and re-base, forward sweep, back
// substitution; so a build of n rows is at most 3 n units, in ceil(3 n / rows) calls), and
// finish() (the host's parse_table_text) runs the same passes to the end at once, with the same
// operations in the same order, so both give the same bits. Sampling in the cycle is a bounded
// binary search plus one cubic. Parsing takes the file's text: the firmware
// does no I/O, the application reads the file. Format: one row per line, 4 numbers separated by
// commas or whitespace; '#' starts a comment; an optional non-numeric first line is a header.
#pragma once

#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "firmware/control/trajectory_sample.hpp"

namespace hip::control {

enum class TableStatus : std::uint8_t {
  kOk = 0,
  kTooFewRows = 1,   // fewer than 2 rows
  kTooManyRows = 2,  // more rows than the fixed capacity
  kTimeNotIncreasing = 3,
  kBadNumber = 4,  // a field is not a number, or a row has not exactly 4 fields
  kNotFinite = 5,
  kBusy = 6,            // the controller is playing or validating a table motion
  kOutOfWorkspace = 7,  // a row's pose lies outside the workspace limits (upload)
  kRowMissing = 8,      // an upload's rows did not arrive complete and in order
};

constexpr std::string_view table_status_name(TableStatus s) noexcept {
  switch (s) {
    case TableStatus::kOk:
      return "ok";
    case TableStatus::kTooFewRows:
      return "too_few_rows";
    case TableStatus::kTooManyRows:
      return "too_many_rows";
    case TableStatus::kTimeNotIncreasing:
      return "time_not_increasing";
    case TableStatus::kBadNumber:
      return "bad_number";
    case TableStatus::kNotFinite:
      return "not_finite";
    case TableStatus::kBusy:
      return "busy";
    case TableStatus::kOutOfWorkspace:
      return "out_of_workspace";
    case TableStatus::kRowMissing:
      return "row_missing";
  }
  return "unknown";
}

struct TableLoadResult {
  TableStatus status = TableStatus::kOk;
  std::size_t line = 0;  // 1-based line (parse) or row (load) of the problem, 0 if none
};

template <typename S, std::size_t N>
class TableTrajectory {
  static_assert(N >= 2);

 public:
  static constexpr std::size_t capacity() noexcept { return N; }
  std::size_t size() const noexcept { return n_; }
  bool loaded() const noexcept { return n_ >= 2 && pass_ == Pass::kNone; }
  bool building() const noexcept { return pass_ != Pass::kNone; }
  S duration() const noexcept { return loaded() ? t_[n_ - 1] : S(0); }
  void clear() noexcept {
    n_ = 0;
    pass_ = Pass::kNone;
  }

  // Appends rows during a load; finish() validates and builds the spline.
  void begin() noexcept {
    clear();
    overflow_ = false;
  }
  void push(S t, const Vec3<S>& q) noexcept {
    if (n_ == N) {
      overflow_ = true;
      return;
    }
    t_[n_] = t;
    q_[n_] = q;
    ++n_;
  }
  // The whole build at once.
  TableLoadResult finish() noexcept {
    TableLoadResult r = start_build();
    while (building()) r = build(n_);
    return r;
  }

  // Starts the build of the pushed rows; build() does the work. A table too short or too long
  // fails here (and is cleared), otherwise the result is kOk and building() is true.
  TableLoadResult start_build() noexcept {
    if (overflow_) return fail(TableStatus::kTooManyRows, N + 1);
    if (n_ < 2) return fail(TableStatus::kTooFewRows, n_);
    pass_ = Pass::kCheck;
    k_ = 0;
    t0_ = t_[0];
    m_[0].setZero();
    m_[n_ - 1].setZero();
    scratch_[0] = S(0);
    return {};
  }

  // At most `rows` units of the build (see the header); the table is loaded() once building()
  // ends with kOk, and cleared when a row fails its check (the row is named).
  TableLoadResult build(std::size_t rows) noexcept {
    for (; rows > 0 && pass_ != Pass::kNone; --rows) {
      switch (pass_) {
        case Pass::kCheck: {  // times relative to the first row: sample(0) is the first pose
          const std::size_t k = k_;
          const S t = t_[k];
          if (!std::isfinite(t) || !q_[k].allFinite()) return fail(TableStatus::kNotFinite, k + 1);
          if (k > 0 && !(t > prev_t_)) return fail(TableStatus::kTimeNotIncreasing, k + 1);
          prev_t_ = t;
          t_[k] = t - t0_;
          if (++k_ == n_) next_pass(Pass::kForward, 1);
          break;
        }
        case Pass::kForward:
          forward_row(k_);
          if (++k_ + 1 >= n_) next_pass(Pass::kBackward, n_ - 2);
          break;
        case Pass::kBackward:
          m_[k_] -= scratch_[k_] * m_[k_ + 1];
          if (--k_ == 0) pass_ = Pass::kNone;
          break;
        case Pass::kNone:
          break;
      }
    }
    return {};
  }

  TrajectorySample<S> sample(S t) const noexcept {
    TrajectorySample<S> s;
    if (n_ < 2) return s;
    if (t <= S(0)) t = S(0);
    if (t >= t_[n_ - 1]) t = t_[n_ - 1];
    std::size_t lo = 0, hi = n_ - 1;  // invariant t_[lo] <= t <= t_[hi]
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      (t_[mid] <= t ? lo : hi) = mid;
    }
    const S h = t_[hi] - t_[lo];
    const S a = (t_[hi] - t) / h, b = (t - t_[lo]) / h;
    const Vec3<S>& m0 = m_[lo];
    const Vec3<S>& m1 = m_[hi];
    s.q = a * q_[lo] + b * q_[hi] + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * (h * h / S(6));
    s.qdot = (q_[hi] - q_[lo]) / h +
             ((S(1) - S(3) * a * a) * m0 + (S(3) * b * b - S(1)) * m1) * (h / S(6));
    s.qddot = a * m0 + b * m1;
    return s;
  }

 private:
  enum class Pass : std::uint8_t { kNone, kCheck, kForward, kBackward };

  TableLoadResult fail(TableStatus st, std::size_t line) noexcept {
    clear();
    return {st, line};
  }

  // A pass over no interior row (two rows: the natural spline is a line) ends the build.
  void next_pass(Pass p, std::size_t k) noexcept {
    k_ = k;
    pass_ = n_ > 2 ? p : Pass::kNone;
  }

  // Natural spline: second derivatives m with m_0 = m_{n-1} = 0 (Press et al., Numerical Recipes);
  // scratch_ holds the modified super-diagonal of the Thomas sweep.
  void forward_row(std::size_t k) noexcept {
    std::array<S, N>& c = scratch_;
    const S h0 = t_[k] - t_[k - 1], h1 = t_[k + 1] - t_[k];
    const Vec3<S> rhs = S(6) * ((q_[k + 1] - q_[k]) / h1 - (q_[k] - q_[k - 1]) / h0);
    const S diag = S(2) * (h0 + h1) - h0 * c[k - 1];
    c[k] = h1 / diag;
    m_[k] = (rhs - h0 * m_[k - 1]) / diag;
  }

  std::array<S, N> t_{};
  std::array<Vec3<S>, N> q_{};
  std::array<Vec3<S>, N> m_{};
  std::array<S, N> scratch_{};
  std::size_t n_ = 0;
  std::size_t k_ = 0;  // the build's row
  S t0_ = S(0), prev_t_ = S(0);
  Pass pass_ = Pass::kNone;
  bool overflow_ = false;
};

namespace detail {
template <typename S>
bool parse_number(std::string_view f, S& out) noexcept {
  if (!f.empty() && f.front() == '+') f.remove_prefix(1);
  const auto r = std::from_chars(f.data(), f.data() + f.size(), out);
  return r.ec == std::errc() && r.ptr == f.data() + f.size();
}
}  // namespace detail

// Parses the text of a table file into `table` (see the header comment for the format).
template <typename S, std::size_t N>
TableLoadResult parse_table_text(std::string_view text, TableTrajectory<S, N>& table) noexcept {
  table.begin();
  std::size_t line_no = 0;
  bool any_row = false;
  while (!text.empty()) {
    const std::size_t eol = text.find('\n');
    std::string_view line = text.substr(0, eol);
    text = eol == std::string_view::npos ? std::string_view{} : text.substr(eol + 1);
    ++line_no;
    if (const auto hash = line.find('#'); hash != std::string_view::npos)
      line = line.substr(0, hash);
    S v[4] = {};
    int fields = 0;
    bool bad = false;
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() &&
             (line[i] == ' ' || line[i] == '\t' || line[i] == ',' || line[i] == '\r'))
        ++i;
      if (i >= line.size()) break;
      std::size_t j = i;
      while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != ',' &&
             line[j] != '\r')
        ++j;
      if (fields >= 4 || !detail::parse_number(line.substr(i, j - i), v[fields])) bad = true;
      ++fields;
      i = j;
    }
    if (fields == 0) continue;  // blank or comment-only
    if (bad || fields != 4) {
      if (!any_row && line_no == 1 && bad) continue;  // a header line
      table.clear();
      return {TableStatus::kBadNumber, line_no};
    }
    any_row = true;
    table.push(v[0], Vec3<S>(v[1], v[2], v[3]));
  }
  return table.finish();  // its errors name the data row (1-based), not the text line
}

}  // namespace hip::control
