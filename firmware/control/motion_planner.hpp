// firmware/control/motion_planner.hpp: plans a commanded motion (trajectory_player.hpp's segments)
// in steps of bounded cost, so that no control cycle carries a whole plan. A plan is one or two
// quintic searches (trajectory_quintic.hpp's QuinticSearch): a move's segment, or a paper / table
// motion's approach (from the present desired state to the main part's start, eq. 36 at t = 0 or
// the table's first row) and its stop (from the main part's end state to rest). Each candidate
// duration costs one segment construction and one exact peak check (quintic_peaks.hpp), and a
// search tries at most kMaxStretch candidates (a stop kStopCandidates), so a plan is at most
// kMaxStretch + kStopCandidates checks; advance(budget) makes at most `budget` of them. Run to the
// end at once (run()), it gives exactly the one-shot plan of TrajectoryPlayer::plan_*.
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/control/trajectory_player.hpp"
#include "firmware/control/trajectory_quintic.hpp"

namespace hip::control {

template <typename S, std::size_t TableN>
class MotionPlanner {
 public:
  using Player = TrajectoryPlayer<S, TableN>;
  using Table = typename Player::Table;
  enum class Progress : std::uint8_t { kIdle, kPlanning, kDone, kFailed };

  bool busy() const noexcept { return stage_ != Stage::kIdle; }
  PlanStatus status() const noexcept { return status_; }  // why the last plan failed
  MotionKind kind() const noexcept { return kind_; }
  void cancel() noexcept { stage_ = Stage::kIdle; }

  // Starts a move (O(1): the searches run in advance()). duration > 0: exactly that long.
  PlanStatus start_move(const TrajectorySample<S>& from, const Vec3<S>& target,
                        const MotionLimits<S>& lim, S duration) noexcept {
    TrajectorySample<S> to;
    to.q = target;
    kind_ = MotionKind::kMove;
    exact_ = duration > S(0);
    if (exact_) {
      search_.start_exact(from, to, duration, lim);
    } else {
      search_.start_shortest(from, to, false, lim);
    }
    stage_ = Stage::kMove;
    return PlanStatus::kOk;
  }

  // Starts a paper or table motion of `duration` s (the table must outlive the motion).
  PlanStatus start_main(MotionKind k, const Table* table, const TrajectorySample<S>& from,
                        const MotionLimits<S>& lim, S duration) noexcept {
    if (!(duration > S(0))) return PlanStatus::kInvalidInput;
    kind_ = k;
    table_ = table;
    duration_ = duration;
    lim_ = lim;
    end_ = Player::main_state(k, table, duration);
    search_.start_shortest(from, Player::main_state(k, table, S(0)), false, lim);
    stage_ = Stage::kApproach;
    return PlanStatus::kOk;
  }

  // Makes at most `budget` candidate checks; on kDone the motion is in `out`, starting at t0.
  Progress advance(int budget, Player& out, S t0) noexcept {
    if (stage_ == Stage::kIdle) return Progress::kIdle;
    while (budget > 0 && stage_ != Stage::kIdle) {
      budget -= search_.advance(budget);
      if (search_.running()) break;
      const QuinticPlanResult& r = search_.result();
      if (r.status != PlanStatus::kOk) {
        // A move of a given duration says why (kTooShort); any other failure is kInfeasible.
        status_ = stage_ == Stage::kMove && exact_ ? r.status : PlanStatus::kInfeasible;
        stage_ = Stage::kIdle;
        return Progress::kFailed;
      }
      switch (stage_) {
        case Stage::kMove:
          out.assemble_move(search_.segment(), t0);
          stage_ = Stage::kIdle;
          return Progress::kDone;
        case Stage::kApproach:
          approach_ = search_.segment();
          search_.start_shortest(end_, TrajectorySample<S>{}, true, lim_);
          stage_ = Stage::kStop;
          break;
        case Stage::kStop:
          out.assemble_main(kind_, table_, t0, approach_, duration_, search_.segment());
          stage_ = Stage::kIdle;
          return Progress::kDone;
        case Stage::kIdle:
          break;
      }
    }
    return Progress::kPlanning;
  }

  // The whole plan at once.
  PlanStatus run(Player& out, S t0) noexcept {
    for (;;) {
      switch (advance(kMaxStretch, out, t0)) {
        case Progress::kDone:
          return PlanStatus::kOk;
        case Progress::kFailed:
          return status_;
        case Progress::kIdle:
          return PlanStatus::kInvalidInput;
        case Progress::kPlanning:
          break;
      }
    }
  }

 private:
  enum class Stage : std::uint8_t { kIdle, kMove, kApproach, kStop };

  QuinticSearch<S> search_{};
  QuinticSegment<S> approach_{};
  TrajectorySample<S> end_{};
  MotionLimits<S> lim_{};
  const Table* table_ = nullptr;
  S duration_ = S(0);
  MotionKind kind_ = MotionKind::kNone;
  PlanStatus status_ = PlanStatus::kOk;
  Stage stage_ = Stage::kIdle;
  bool exact_ = false;
};

}  // namespace hip::control
