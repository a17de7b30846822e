// Sub-contact slots (PairTable::pp_slots / pw_slots): a candidate pair of a K-slot cell is K
// consecutive rows of the candidate list, and its kernel puts each contact it finds into a row so
// that a contact keeps its row, and with it its law history (tangential spring), from step to
// step. Each row's kernel state holds the contact point of the previous step in the body frame of
// body a (3 doubles) and a flag (1: the row held a contact). Assignment, deterministic: the
// (contact, previous row) pairs whose points lie within rho are taken nearest first; a contact left
// over takes the first row that held nothing, else the first row whose old contact has gone (its
// history is cleared: it is a new contact). Rows without a contact are not touching, so the law
// ends their history as for any contact that opens. Used by the level-set and hull kernels.
#pragma once

#include "contact/contact_set.h"
#include "core/error.h"

#include <algorithm>
#include <string>

namespace ss::pairs {

/// Kernel state per slot row: previous point (body frame of a) and the flag.
constexpr int kSlotState = 4;

/// Checks that [begin, end) of s is made of whole K-row pairs with slot state; `who` names the
/// kernel family in the message.
template <int K>
void check_slot_batch(const ContactSet& s, std::size_t begin, std::size_t end, const char* who) {
  if ((end - begin) % K != 0 || s.kernel_stride < kSlotState)
    throw RuntimeError(std::string(who) + " batch [" + std::to_string(begin) + ", " +
                       std::to_string(end) + ") is not made of " + std::to_string(K) +
                       "-row sub-contact pairs with slot state");
  for (std::size_t i = begin; i < end; i += K)
    if (s.a[i] != s.a[i + K - 1] || s.b[i] != s.b[i + K - 1])
      throw RuntimeError(std::string(who) + " batch: a pair's sub-contact rows are not consecutive");
}

/// Marks the K rows from i0 as not touching (no contact this step).
template <int K>
void clear_slot_rows(ContactSet& s, std::size_t i0) {
  const auto ks = static_cast<std::size_t>(s.kernel_stride);
  for (std::size_t r = i0; r < i0 + K; ++r) {
    s.touching[r] = 0;
    s.kernel_state[r * ks + 3] = 0.0;
  }
}

/// Puts the n <= K contacts c[] of the pair at rows [i0, i0 + K) into their slots (see the file
/// comment). (xa, Ra): pose of body a, whose frame holds the remembered points.
template <int K>
void assign_slots(const ContactGeom* c, int n, ContactSet& s, std::size_t i0, const Vec3& xa,
                  const Mat3& Ra, double rho) {
  const auto ks = static_cast<std::size_t>(s.kernel_stride);
  const auto hs = static_cast<std::size_t>(s.stride);
  Vec3 q[K];
  for (int p = 0; p < n; ++p) q[p] = Ra.transpose() * (c[p].point - xa);
  int slot_of[K], patch_in[K];
  std::fill(slot_of, slot_of + K, -1);
  std::fill(patch_in, patch_in + K, -1);
  struct Match {  // (distance^2, contact, slot) within rho
    double d2;
    int p, k;
  };
  Match m[K * K];
  int nm = 0;
  for (int k = 0; k < K; ++k) {
    const double* st = &s.kernel_state[(i0 + k) * ks];
    if (st[3] == 0.0) continue;
    const Vec3 prev(st[0], st[1], st[2]);
    for (int p = 0; p < n; ++p) {
      const double d2 = (q[p] - prev).squaredNorm();
      if (d2 < rho * rho) m[nm++] = {d2, p, k};
    }
  }
  std::sort(m, m + nm, [](const Match& x, const Match& y) {
    if (x.d2 != y.d2) return x.d2 < y.d2;
    if (x.p != y.p) return x.p < y.p;
    return x.k < y.k;
  });
  for (int t = 0; t < nm; ++t)
    if (slot_of[m[t].p] < 0 && patch_in[m[t].k] < 0) {
      slot_of[m[t].p] = m[t].k;
      patch_in[m[t].k] = m[t].p;
    }
  for (int p = 0; p < n; ++p) {
    if (slot_of[p] >= 0) continue;
    int k = -1;
    for (int j = 0; j < K && k < 0; ++j)
      if (patch_in[j] < 0 && s.kernel_state[(i0 + j) * ks + 3] == 0.0) k = j;
    if (k < 0) {
      for (int j = 0; j < K && k < 0; ++j)
        if (patch_in[j] < 0) k = j;
      // The row's old contact has gone: this is a new contact, without the old spring.
      for (std::size_t h = 0; h < hs; ++h) s.hist[(i0 + k) * hs + h] = 0.0;
    }
    slot_of[p] = k;
    patch_in[k] = p;
  }
  for (int k = 0; k < K; ++k) {
    const std::size_t r = i0 + k;
    double* st = &s.kernel_state[r * ks];
    const int p = patch_in[k];
    if (p < 0) {
      s.touching[r] = 0;
      st[3] = 0.0;
      continue;
    }
    s.touching[r] = 1;
    s.geom[r] = c[p];
    st[0] = q[p].x();
    st[1] = q[p].y();
    st[2] = q[p].z();
    st[3] = 1.0;
  }
}

}  // namespace ss::pairs
