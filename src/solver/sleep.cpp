#include "solver/sleep.h"

#include <algorithm>
#include <tuple>

namespace ss {

namespace {

// Calls fn(row, partner_or_wall) for each row of body i in set S (its gather list). For a
// particle set the second argument is the other body, for a wall set the wall index.
template <class Fn>
inline void for_rows(const World& w, const ContactSet& S, bool wall_set, std::uint32_t i, Fn&& fn) {
  if (S.gather_offset.size() != w.bodies.size() + 1) return;
  const std::uint32_t* const body = w.elems.body.data();
  for (std::uint32_t k = S.gather_offset[i]; k < S.gather_offset[i + 1]; ++k) {
    const std::int32_t e = S.gather_entry[k];
    const auto r = static_cast<std::size_t>(e >= 0 ? e : -e - 1);
    if (wall_set) {
      fn(r, S.b[r]);
    } else {
      fn(r, e >= 0 ? body[S.b[r]] : body[S.a[r]]);
    }
  }
}

inline bool wall_moves(const World& w, std::uint32_t wall) { return !w.walls[wall].velocity.isZero(0.0); }

}  // namespace

bool Sleep::row_frozen(const World& w, bool wall_set, std::size_t r) const {
  const ContactSet& S = wall_set ? w.pw : w.pp;
  const std::uint32_t* const body = w.elems.body.data();
  if (!asleep_[body[S.a[r]]]) return false;
  return wall_set ? !wall_moves(w, S.b[r]) : asleep_[body[S.b[r]]] != 0;
}

void Sleep::mark_all_rows(World& w) {
  for (int s = 0; s < 2; ++s) {
    ContactSet& S = s ? w.pw : w.pp;
    // With no sleeper (always, with deactivation off) the flags stay empty: the contact pass
    // then takes its chunks whole.
    if (n_asleep_ == 0 || asleep_.size() != w.bodies.size()) {
      S.frozen.clear();
      continue;
    }
    S.frozen.assign(S.size(), 0);
    for (std::size_t r = 0; r < S.size(); ++r) S.frozen[r] = row_frozen(w, s == 1, r) ? 1 : 0;
  }
}

void Sleep::mark_rows_of(World& w, std::uint32_t i) {
  for (int s = 0; s < 2; ++s) {
    ContactSet& S = s ? w.pw : w.pp;
    if (S.frozen.size() != S.size()) S.frozen.assign(S.size(), 0);  // the first sleeper
    for_rows(w, S, s == 1, i, [&](std::size_t r, std::uint32_t) {
      S.frozen[r] = row_frozen(w, s == 1, r) ? 1 : 0;
    });
  }
}

namespace {
// The index of each row among the rows of its pair (K-slot pairs repeat (a, b) K times in a row).
std::vector<std::uint32_t> slot_index(const ContactSet& S) {
  std::vector<std::uint32_t> k(S.size(), 0);
  for (std::size_t r = 1; r < S.size(); ++r)
    if (S.a[r] == S.a[r - 1] && S.b[r] == S.b[r - 1]) k[r] = k[r - 1] + 1;
  return k;
}
}  // namespace

Sleep::FrozenRows Sleep::collect(const ContactSet& S) {
  FrozenRows f;
  if (S.frozen.size() != S.size()) return f;
  const std::vector<std::uint32_t> k = slot_index(S);
  for (std::size_t r = 0; r < S.size(); ++r) {
    if (!S.frozen[r]) continue;
    f.a.push_back(S.a[r]);
    f.b.push_back(S.b[r]);
    f.k.push_back(k[r]);
    f.touching.push_back(S.touching[r]);
    f.force.push_back(S.force[r]);
    if (S.has_couple) f.couple.push_back(S.couple[r]);
    f.geom.push_back(S.geom[r]);
  }
  return f;
}

std::size_t Sleep::apply(ContactSet& S, const FrozenRows& f) {
  if (f.size() == 0) {
    S.frozen.clear();
    return 0;
  }
  S.frozen.assign(S.size(), 0);
  // The saved rows by key, then each row of S looked up in them.
  std::vector<std::uint32_t> order(f.size());
  for (std::uint32_t q = 0; q < order.size(); ++q) order[q] = q;
  auto key = [&](std::uint32_t q) { return std::tuple(f.a[q], f.b[q], f.k[q]); };
  std::sort(order.begin(), order.end(), [&](std::uint32_t x, std::uint32_t y) { return key(x) < key(y); });
  const std::vector<std::uint32_t> k = slot_index(S);
  std::size_t matched = 0;
  for (std::size_t r = 0; r < S.size(); ++r) {
    const auto want = std::tuple(S.a[r], S.b[r], k[r]);
    const auto it = std::lower_bound(order.begin(), order.end(), want,
                                     [&](std::uint32_t q, const auto& v) { return key(q) < v; });
    if (it == order.end() || key(*it) != want) continue;
    const std::uint32_t q = *it;
    S.frozen[r] = 1;
    S.touching[r] = f.touching[q];
    S.force[r] = f.force[q];
    if (S.has_couple && q < f.couple.size()) S.couple[r] = f.couple[q];
    S.geom[r] = f.geom[q];
    ++matched;
  }
  return matched;
}

Sleep::State Sleep::state(const World& w) const {
  State s{asleep_, rest_, wall_v_, {}};
  s.rows[0] = collect(w.pp);
  s.rows[1] = collect(w.pw);
  return s;
}

void Sleep::wake(std::uint32_t i) {
  asleep_[i] = 0;
  rest_[i] = 0;
  --n_asleep_;
  changed_.push_back(i);
}

void Sleep::put_to_sleep(World& w, std::uint32_t i) {
  asleep_[i] = 1;
  ++n_asleep_;
  w.bodies.v[i].setZero();
  w.bodies.L[i].setZero();
  w.bodies.w[i].setZero();
  changed_.push_back(i);
}

void Sleep::wake_all(World& w) {
  for (std::size_t i = 0; i < asleep_.size(); ++i)
    if (asleep_[i]) {
      asleep_[i] = 0;
      rest_[i] = 0;
    }
  n_asleep_ = 0;
  mark_all_rows(w);
}

void Sleep::begin_step(World& w) {
  const std::size_t nb = w.bodies.size();
  if (asleep_.size() != nb) {
    asleep_.resize(nb, 0);
    rest_.resize(nb, 0);
  }
  speed_.resize(nb, 0.0);
  bool walls_changed = wall_v_.size() != w.walls.size();
  for (std::size_t k = 0; !walls_changed && k < w.walls.size(); ++k)
    walls_changed = w.walls[k].velocity != wall_v_[k];
  if (walls_changed) {
    wall_v_.resize(w.walls.size());
    for (std::size_t k = 0; k < w.walls.size(); ++k) wall_v_[k] = w.walls[k].velocity;
    if (n_asleep_) wake_all(w);
  }
  // Bodies added or removed since the last step: a sleeper that touches a removed body wakes
  // (the removed body's rows are still in the lists until this step's rebuild).
  if (!epoch_seen_ || w.pose_epoch != epoch_) {
    epoch_seen_ = true;
    epoch_ = w.pose_epoch;
    if (n_asleep_ && w.pp.gather_offset.size() != nb + 1) {
      wake_all(w);  // bodies were added since the lists were built: their rows are not known
    } else if (n_asleep_) {
      changed_.clear();
      for (std::uint32_t i = 0; i < nb; ++i) {
        if (!asleep_[i]) continue;
        bool lost = !w.bodies.alive[i];
        for_rows(w, w.pp, false, i, [&](std::size_t r, std::uint32_t j) {
          lost = lost || (w.pp.touching[r] && !w.bodies.alive[j]);
        });
        if (lost) wake(i);
      }
      for (std::uint32_t i : changed_) mark_rows_of(w, i);
      changed_.clear();
    }
  }
}

void Sleep::end_step(World& w) {
  const BodyArrays& B = w.bodies;
  const std::size_t nb = B.size();
  const double v = o_.speed;
  const std::int64_t need = o_.steps;
  changed_.clear();
  for (std::uint32_t i = 0; i < nb; ++i) {
    if (!B.alive[i]) {
      if (asleep_[i]) wake(i);
      rest_[i] = 0;
      continue;
    }
    if (asleep_[i]) continue;
    rest_[i] = speed_[i] < v ? std::min(rest_[i] + 1, need) : 0;
  }
  // Wake: a sleeper touched by a body that moves, or by a moving wall. Frozen rows join two
  // sleepers (or a sleeper and a wall at rest): they cannot wake anything.
  if (n_asleep_) {
    for (std::uint32_t i = 0; i < nb; ++i) {
      if (!asleep_[i]) continue;
      bool woken = false;
      for_rows(w, w.pp, false, i, [&](std::size_t r, std::uint32_t j) {
        if (woken || !w.pp.touching[r] || (!w.pp.frozen.empty() && w.pp.frozen[r])) return;
        woken = !asleep_[j] && speed_[j] >= v;
      });
      for_rows(w, w.pw, true, i, [&](std::size_t r, std::uint32_t k) {
        woken = woken || (w.pw.touching[r] && wall_moves(w, k));
      });
      if (woken) wake(i);
    }
  }
  // Sleep: at rest for `steps` steps, and so is every body it touches; no wall it touches moves.
  for (std::uint32_t i = 0; i < nb; ++i) {
    if (!B.alive[i] || asleep_[i] || rest_[i] < need) continue;
    bool ok = true;
    for_rows(w, w.pp, false, i, [&](std::size_t r, std::uint32_t j) {
      ok = ok && (!w.pp.touching[r] || asleep_[j] || rest_[j] >= need);
    });
    for_rows(w, w.pw, true, i, [&](std::size_t r, std::uint32_t k) {
      ok = ok && !(w.pw.touching[r] && wall_moves(w, k));
    });
    if (ok) put_to_sleep(w, i);
  }
  for (std::uint32_t i : changed_) mark_rows_of(w, i);
  changed_.clear();
}

bool Sleep::restore(World& w, State s) {
  asleep_ = std::move(s.asleep);
  rest_ = std::move(s.rest);
  wall_v_ = std::move(s.wall_velocity);
  speed_.assign(w.bodies.size(), 0.0);
  n_asleep_ = static_cast<std::size_t>(std::count(asleep_.begin(), asleep_.end(), std::uint8_t{1}));
  // The read moved pose_epoch on: the removed-body check of the next step runs again, as it
  // would have found nothing new in the run that wrote the checkpoint unless a body was removed
  // in its last step (then it runs in both).
  epoch_seen_ = false;
  // The frozen rows are those of the run that wrote it, each found in the lists read (not marked
  // again: a wall's velocity may have changed since its last step, which the next step sees).
  const bool ok = apply(w.pp, s.rows[0]) == s.rows[0].size() && apply(w.pw, s.rows[1]) == s.rows[1].size();
  if (!ok) mark_all_rows(w);
  return ok;
}

}  // namespace ss
