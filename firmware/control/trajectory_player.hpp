// firmware/control/trajectory_player.hpp: plays one planned motion as a chain of segments, each
// joined to the next with q, qdot and qddot continuous:
//   approach  a minimum-jerk quintic from the current desired state to the main part's start
//             state (position, velocity and acceleration: trajectory_quintic.hpp explains why);
//   main      the paper trajectory (eq. 36, 8 s), a loaded table, or nothing (a point-to-point
//             move is an approach to rest at the target);
//   stop      a quintic from the main part's end state to rest (eq. 36 ends moving at t = 8 s),
//             also used to stop any motion early on request or on a hold reaction;
//   done      rest at the stop's end pose.
// Planning is motion_planner.hpp's (the controller spreads it over cycles with a bounded cost in
// each); plan_move / plan_paper / plan_table here run the same planner to the end at once.
// sample() is cheap and allocation-free.
#pragma once

#include <cstdint>
#include <string_view>

#include "firmware/control/trajectory_paper.hpp"
#include "firmware/control/trajectory_quintic.hpp"
#include "firmware/control/trajectory_table.hpp"

namespace hip::control {

template <typename S, std::size_t TableN>
class MotionPlanner;  // motion_planner.hpp

enum class MotionKind : std::uint8_t { kNone = 0, kMove = 1, kPaper = 2, kTable = 3 };
enum class MotionPhase : std::uint8_t { kIdle = 0, kApproach = 1, kMain = 2, kStop = 3, kDone = 4 };

constexpr std::string_view motion_phase_name(MotionPhase p) noexcept {
  switch (p) {
    case MotionPhase::kIdle:
      return "idle";
    case MotionPhase::kApproach:
      return "approach";
    case MotionPhase::kMain:
      return "main";
    case MotionPhase::kStop:
      return "stop";
    case MotionPhase::kDone:
      return "done";
  }
  return "unknown";
}

template <typename S, std::size_t TableN>
class TrajectoryPlayer {
 public:
  using Table = TableTrajectory<S, TableN>;

  struct Sampled {
    TrajectorySample<S> s;
    MotionPhase phase = MotionPhase::kIdle;
    S main_time = S(0);  // time into the main part (0 outside it)
  };

  MotionKind kind() const noexcept { return kind_; }
  bool active() const noexcept { return kind_ != MotionKind::kNone; }
  void clear() noexcept { kind_ = MotionKind::kNone; }
  S approach_duration() const noexcept { return approach_.duration(); }
  S main_duration() const noexcept { return main_T_; }
  S stop_duration() const noexcept { return stop_.duration(); }
  S total_duration() const noexcept { return stop_start_ + stop_.duration(); }

  // A point-to-point move from `from` to rest at `target`, starting at time t0 (s); taking
  // exactly `duration` s when it is > 0 (kTooShort if the limits do not allow it), else the
  // shortest within the limits.
  PlanStatus plan_move(const TrajectorySample<S>& from, const Vec3<S>& target,
                       const MotionLimits<S>& lim, S t0, S duration = S(0)) noexcept;

  // Approach, eq. 36 for `duration` seconds (the paper's 8 s by default), stop.
  PlanStatus plan_paper(const TrajectorySample<S>& from, const MotionLimits<S>& lim, S t0,
                        S duration = kPaperTrajectoryDuration<S>) noexcept;

  // Approach, the table over its whole duration, stop. The table must outlive the motion.
  PlanStatus plan_table(const TrajectorySample<S>& from, const Table& table,
                        const MotionLimits<S>& lim, S t0) noexcept;

  // The planner's results (motion_planner.hpp): a move's one segment (rest at its end), or
  // approach, main part and stop.
  void assemble_move(const QuinticSegment<S>& seg, S t0) noexcept {
    begin(MotionKind::kMove, t0, seg, S(0));
    table_ = nullptr;
    stop_ = QuinticSegment<S>(seg.sample(seg.duration()), seg.sample(seg.duration()), S(0));
  }
  void assemble_main(MotionKind k, const Table* table, S t0, const QuinticSegment<S>& approach,
                     S duration, const QuinticSegment<S>& stop) noexcept {
    table_ = table;
    begin(k, t0, approach, duration);
    stop_ = stop;
  }

  // The main part's state of a paper or table motion at its own time tm, before it is planned.
  static TrajectorySample<S> main_state(MotionKind k, const Table* table, S tm) noexcept {
    return k == MotionKind::kTable && table ? table->sample(tm) : paper_trajectory(tm);
  }

  // Replaces the rest of the motion by a smooth stop from its state at time `now`, within the
  // cycle that asks (a stop request or a fault's hold reaction): one sample, at most
  // kStopCandidates segment constructions and exact peak checks (trajectory_quintic.hpp's
  // bisection, quintic_peaks.hpp's fixed cost each) and one more construction.
  PlanStatus stop_at(S now, const MotionLimits<S>& lim) noexcept {
    if (!active()) return PlanStatus::kInvalidInput;
    const Sampled cur = sample(now);
    if (cur.phase == MotionPhase::kDone) return PlanStatus::kOk;
    QuinticSegment<S> seg;
    const auto r = control::plan_stop(cur.s, lim, seg);
    if (r.status != PlanStatus::kOk) return r.status;
    // Re-base: the stop starts now; approach and main end now.
    const S rel = now - t0_;
    if (cur.phase == MotionPhase::kApproach) {
      approach_end_ = rel;
      main_T_ = S(0);
    } else if (cur.phase == MotionPhase::kMain) {
      main_T_ = rel - approach_end_;
    }
    stop_start_ = rel;
    stop_ = seg;
    return PlanStatus::kOk;
  }

  Sampled sample(S now) const noexcept {
    Sampled out;
    if (!active()) return out;
    const S t = now - t0_;
    if (t < approach_end_) {
      out.phase = MotionPhase::kApproach;
      out.s = approach_.sample(t);
    } else if (t < stop_start_) {
      out.phase = MotionPhase::kMain;
      out.main_time = t - approach_end_;
      out.s = main_sample(out.main_time);
    } else if (t < stop_start_ + stop_.duration()) {
      out.phase = MotionPhase::kStop;
      out.s = stop_.sample(t - stop_start_);
    } else {
      out.phase = MotionPhase::kDone;
      out.s = stop_.sample(stop_.duration());
    }
    return out;
  }

  // The main part's state at its own time tm (for planning checks and tests).
  TrajectorySample<S> main_sample(S tm) const noexcept {
    switch (kind_) {
      case MotionKind::kPaper:
        return paper_trajectory(tm);
      case MotionKind::kTable:
        return table_->sample(tm);
      default:
        return approach_.sample(approach_.duration());
    }
  }

 private:
  void begin(MotionKind k, S t0, const QuinticSegment<S>& approach, S main_T) noexcept {
    kind_ = k;
    t0_ = t0;
    approach_ = approach;
    approach_end_ = approach.duration();
    main_T_ = main_T;
    stop_start_ = approach_end_ + main_T;
  }

  MotionKind kind_ = MotionKind::kNone;
  const Table* table_ = nullptr;
  S t0_ = S(0);
  QuinticSegment<S> approach_{};
  QuinticSegment<S> stop_{};
  S approach_end_ = S(0);
  S main_T_ = S(0);
  S stop_start_ = S(0);
};

}  // namespace hip::control

#include "firmware/control/motion_planner.hpp"  // the planner the plan_* functions run

namespace hip::control {

template <typename S, std::size_t TableN>
PlanStatus TrajectoryPlayer<S, TableN>::plan_move(const TrajectorySample<S>& from,
                                                  const Vec3<S>& target, const MotionLimits<S>& lim,
                                                  S t0, S duration) noexcept {
  MotionPlanner<S, TableN> p;
  const PlanStatus st = p.start_move(from, target, lim, duration);
  return st == PlanStatus::kOk ? p.run(*this, t0) : st;
}

template <typename S, std::size_t TableN>
PlanStatus TrajectoryPlayer<S, TableN>::plan_paper(const TrajectorySample<S>& from,
                                                   const MotionLimits<S>& lim, S t0,
                                                   S duration) noexcept {
  MotionPlanner<S, TableN> p;
  const PlanStatus st = p.start_main(MotionKind::kPaper, nullptr, from, lim, duration);
  return st == PlanStatus::kOk ? p.run(*this, t0) : st;
}

template <typename S, std::size_t TableN>
PlanStatus TrajectoryPlayer<S, TableN>::plan_table(const TrajectorySample<S>& from,
                                                   const Table& table, const MotionLimits<S>& lim,
                                                   S t0) noexcept {
  if (!table.loaded()) return PlanStatus::kInvalidInput;
  MotionPlanner<S, TableN> p;
  const PlanStatus st = p.start_main(MotionKind::kTable, &table, from, lim, table.duration());
  return st == PlanStatus::kOk ? p.run(*this, t0) : st;
}

}  // namespace hip::control
