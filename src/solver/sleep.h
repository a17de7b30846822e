// Deactivation of bodies at rest ("sleep"), off unless the scene asks for it
// (solver.deactivation; docs/models.md, "Bodies at rest").
//
// A live body falls asleep when its fastest point (|v| + |w| L) and that of every body it touches
// have stayed below `speed` for `steps` steps in a row, and no wall it touches moves. A sleeper is
// not integrated (v = L = w = 0 from then on, its pose fixed), and the candidates between two
// sleepers, or between a sleeper and a wall at rest, are not computed (ContactSet::frozen): their
// force, couple, history and touching flag stay as they were, which is what a pair that does not
// move would compute again. A sleeper wakes, and is integrated again from the next step on, when
//   - a body it touches moves at `speed` or faster,
//   - a wall it touches moves,
//   - a body it touches is removed (a sink),
//   - any wall's velocity changes (a stage begins, a motion stops): then every sleeper wakes.
// Every decision is made in one serial pass in body order: the same on any thread count.
#pragma once

#include "contact/contact_set.h"
#include "solver/world.h"

#include <cstdint>
#include <vector>

namespace ss {

struct SleepOptions {
  bool on = false;
  double speed = 0;        ///< m/s: a body slower than this (fastest point) is at rest
  std::int64_t steps = 0;  ///< steps a body and its neighbours must stay at rest before it sleeps
};

class Sleep {
 public:
  explicit Sleep(const SleepOptions& o = {}) : o_(o) {}
  bool on() const { return o_.on; }
  const SleepOptions& options() const { return o_; }

  /// Before the walls move and the lists are rebuilt: sizes the arrays to the bodies, wakes every
  /// sleeper if a wall's velocity changed since the last step, and (when bodies were added or
  /// removed) the sleepers that touch a removed body.
  void begin_step(World& w);
  /// After a rebuild of the candidate lists: marks the frozen rows anew (their state came
  /// through the merge).
  void mark_all_rows(World& w);
  /// After the body pass, whose per-body speeds are in speed(): counts rest, wakes and puts to
  /// sleep, and marks the rows of the bodies that changed.
  void end_step(World& w);

  /// Per body: 1 while asleep (nullptr-safe views for the body pass).
  const std::vector<std::uint8_t>& asleep() const { return asleep_; }
  /// Per body: the speed the body pass measured this step (0 for sleepers and dead bodies).
  std::vector<double>& speed() { return speed_; }
  /// Sleepers now.
  std::size_t sleeping() const { return n_asleep_; }

  /// The contact state of the frozen rows of one set, for checkpoints (which keep neither
  /// touching flags nor forces; across a rebuild merge_candidates carries them). Key: the
  /// elements (a, b) and the row's index k among the K rows of its pair.
  struct FrozenRows {
    std::vector<std::uint32_t> a, b;
    std::vector<std::uint32_t> k;
    std::vector<std::uint8_t> touching;
    std::vector<Vec3> force, couple;  ///< couple: only in a set that has one
    std::vector<ContactGeom> geom;
    std::size_t size() const { return a.size(); }
  };

  /// The state a checkpoint keeps (the arrays, the wall velocities of the last step, and the
  /// frozen rows of the particle and the wall set).
  struct State {
    std::vector<std::uint8_t> asleep;
    std::vector<std::int64_t> rest;
    std::vector<Vec3> wall_velocity;
    FrozenRows rows[2];
  };
  State state(const World& w) const;
  /// Restores a checkpoint's state (its arrays checked by the caller against the world): the
  /// frozen rows are the state's, found by key in w's lists. False when one is not there (the
  /// checkpoint does not fit).
  [[nodiscard]] bool restore(World& w, State s);
  /// Wakes every sleeper (rest counts start again).
  void wake_all(World& w);

 private:
  void wake(std::uint32_t i);
  void put_to_sleep(World& w, std::uint32_t i);
  void mark_rows_of(World& w, std::uint32_t i);
  bool row_frozen(const World& w, bool wall_set, std::size_t r) const;
  static FrozenRows collect(const ContactSet& S);
  /// Makes the rows of S that match `f` the frozen ones, with `f`'s state; returns how many matched.
  static std::size_t apply(ContactSet& S, const FrozenRows& f);
  SleepOptions o_;
  std::vector<std::uint8_t> asleep_;
  std::vector<std::int64_t> rest_;
  std::vector<double> speed_;
  std::vector<Vec3> wall_v_;
  std::vector<std::uint32_t> changed_;
  std::uint64_t epoch_ = 0;
  bool epoch_seen_ = false;
  std::size_t n_asleep_ = 0;
};

}  // namespace ss
